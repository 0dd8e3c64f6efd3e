// Snapshots of a run: the arena and obstacles to scale, each target with its
// sector circle and sector lines, agents coloured by the target they chose
// (the paper's "chameleon" colouring), trails, a scale bar and the step.
// PNG through cairo, SVG as plain XML; both from the same drawing code.
// Reads only what a run wrote (run.json and trace.csv).
#pragma once

#include "entrap/export.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "entrap/indicators.hpp"
#include "entrap/scene.hpp"
#include "entrap/state.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// A run read back from its folder.
struct RunRecord {
  std::shared_ptr<const Scene> scene;
  IndicatorParams indicators;
  std::vector<State> states;  // one per step written, from step 0
};

// Reads run.json and trace.csv of a run folder. Throws std::runtime_error
// naming the file when they are missing or malformed.
RunRecord load_run(const std::filesystem::path& dir);

struct RenderOptions {
  std::vector<std::int64_t> steps;  // the moments drawn side by side (empty: the last step)
  int trail = 30;                   // steps of trail behind each agent
  int panel_width = 600;            // pixels per panel
  // Each agent's geodesic path to its committed target (scenes with a
  // navigation graph: AGENT's geodesic mode), dashed in the target's colour.
  bool paths = false;
};

struct Rgb {
  double r, g, b;  // in [0, 1]
};
// The colour of target k (and of the agents committed to it); grey for -1.
Rgb target_colour(int k);

// Where world point p (metres) lands in panel `panel` of a picture of `run`.
Vec2 world_to_pixel(const RunRecord& run, const RenderOptions& o, int panel, Vec2 p);
// Picture size in pixels.
std::pair<int, int> picture_size(const RunRecord& run, const RenderOptions& o);

// Writes the picture as PNG (cairo) or SVG. Throws on an unknown step or a
// file that cannot be written.
void render_png(const RunRecord& run, const RenderOptions& o, const std::filesystem::path& out);
void render_svg(const RunRecord& run, const RenderOptions& o, const std::filesystem::path& out);

// The picture as pixels: `width` x `height`, rows top to bottom, 3 bytes
// (red, green, blue) per pixel (the frames `entrap render --video` pipes to
// ffmpeg). Throws on an unknown step.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};
RgbImage render_rgb(const RunRecord& run, const RenderOptions& o);

}  // namespace entrap

ENTRAP_PUBLIC_END
