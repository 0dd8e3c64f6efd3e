#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "progress.hpp"
#include "util.hpp"
#include "entrap/render/render.hpp"

namespace entrap::app {

namespace {

struct RenderCommand {
  std::string dir;
  std::string steps;  // "0,14,240,266"
  int trail = 30;
  int width = 600;
  bool paths = false;
  std::string name;
  std::string video;  // .mp4 or .gif
  int fps = 20;
  int every = 1;
};

// A path quoted for the shell.
std::string quoted(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Every `every`-th step drawn by the snapshot renderer, encoded by ffmpeg.
int render_video(const RunRecord& run, const RenderCommand& o) {
  namespace fs = std::filesystem;
  const fs::path out = o.video;
  const std::string ext = out.extension().string();
  if (ext != ".mp4" && ext != ".gif")
    throw ScenarioError("--video", 0, 0, "", "the file must end in .mp4 or .gif, got '" + out.string() + "'");
  if (std::system("command -v ffmpeg > /dev/null 2>&1") != 0) {
    std::fprintf(stderr, "entrap: --video needs ffmpeg on the PATH (Debian package ffmpeg; scripts/setup.sh installs it)\n");
    return internal_error;
  }
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  RenderOptions ro;
  ro.trail = o.trail;
  ro.panel_width = o.width;
  ro.paths = o.paths;
  ro.steps = {0};
  const auto [w, h] = picture_size(run, ro);
  // Frames go to ffmpeg through a pipe as raw pixels (nothing on disk but
  // the video, written to a temporary name and renamed when ffmpeg is done).
  const std::string filter = ext == ".gif" ? "fps=" + std::to_string(o.fps) + ",split[a][b];[a]palettegen[p];[b][p]paletteuse"
                                           : "scale=trunc(iw/2)*2:trunc(ih/2)*2";
  const fs::path tmp = parent / ("." + out.filename().string() + ".tmp" + ext);
  const std::string cmd = "ffmpeg -y -loglevel error -f rawvideo -pix_fmt rgb24 -s " + std::to_string(w) + "x" + std::to_string(h) +
                          " -framerate " + std::to_string(o.fps) + " -i - -vf " + quoted(filter) +
                          (ext == ".mp4" ? " -pix_fmt yuv420p -c:v libx264" : "") + " " + quoted(tmp.string());
  FILE* pipe = popen(cmd.c_str(), "w");
  if (!pipe) {
    std::fprintf(stderr, "entrap: cannot start ffmpeg\n");
    return internal_error;
  }
  const std::int64_t last = run.states.back().step;
  Progress progress("video " + out.filename().string(), last / o.every + 1, "frame");
  int n = 0;
  bool written = true;
  catch_interrupts();
  for (std::int64_t k = 0; k <= last && written; k += o.every) {
    ro.steps = {k};
    const RgbImage img = render_rgb(run, ro);
    written = std::fwrite(img.rgb.data(), 1, img.rgb.size(), pipe) == img.rgb.size();
    progress.update(++n);
    if (interrupted()) {
      written = false;
      break;
    }
  }
  progress.finish();
  const int rc = pclose(pipe);
  if (!written || rc != 0) {
    std::error_code ec;
    fs::remove(tmp, ec);
    if (interrupted()) {
      std::fprintf(stderr, "entrap: interrupted; no video was written\n");
      return 130;
    }
    std::fprintf(stderr, "entrap: ffmpeg failed (status %d) encoding %s\n", rc, out.string().c_str());
    return internal_error;
  }
  fs::rename(tmp, out);
  std::printf("wrote %s (%d frames at %d per second)\n", out.string().c_str(), n, o.fps);
  return ok;
}

int render(const RenderCommand& o) {
  namespace fs = std::filesystem;
  RenderOptions ro;
  ro.trail = o.trail;
  ro.panel_width = o.width;
  ro.paths = o.paths;
  std::stringstream ss(o.steps);
  for (std::string part; std::getline(ss, part, ',');) {
    if (part.empty()) continue;
    char* end = nullptr;
    const long long k = std::strtoll(part.c_str(), &end, 10);
    if (*end != '\0' || k < 0) throw ScenarioError("--steps", 0, 0, "", "expected step numbers like 0,14,240,266, got '" + part + "'");
    ro.steps.push_back(k);
  }
  RunRecord run;
  try {
    run = load_run(o.dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "entrap: %s\n", e.what());
    return bad_input;
  }
  if (!o.video.empty()) return render_video(run, o);
  for (const auto k : ro.steps)
    if (k > run.states.back().step)
      throw ScenarioError("--steps", 0, 0, "",
                          "step " + std::to_string(k) + " is not in the run (steps 0 to " + std::to_string(run.states.back().step) + ")");
  std::string name = o.name;
  if (name.empty()) {
    name = ro.steps.empty() ? "snapshot" : "snapshots";
    for (const auto k : ro.steps) name += "-" + std::to_string(k);
  }
  // Written under temporary names, then renamed: no half-written picture.
  for (const char* ext : {".png", ".svg"}) {
    const fs::path final_path = fs::path(o.dir) / (name + ext);
    const fs::path tmp = fs::path(o.dir) / ("." + name + ext + ".tmp");
    if (std::string(ext) == ".png")
      render_png(run, ro, tmp);
    else
      render_svg(run, ro, tmp);
    fs::rename(tmp, final_path);
    std::printf("wrote %s\n", final_path.string().c_str());
  }
  return ok;
}

}  // namespace

std::function<int()> add_render(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("render", "Draw PNG and SVG snapshots of a run folder");
  auto o = std::make_shared<RenderCommand>();
  cmd->add_option("run", o->dir, "A run folder (written by entrap run)")->required();
  cmd->add_option("--steps", o->steps, "Moments drawn side by side, e.g. 0,14,240,266 (default: the last step)");
  cmd->add_option("--trail", o->trail, "Steps of trail behind each agent")->capture_default_str()->check(whole_number(0, 1000000000));
  cmd->add_flag("--paths", o->paths, "Draw each agent's geodesic path to its target (controller.agent.navigation: geodesic)");
  cmd->add_option("--width", o->width, "Pixels per panel")->capture_default_str()->check(whole_number(100, 10000));
  cmd->add_option("--name", o->name, "File name without extension (default: snapshot or snapshots-STEPS)");
  cmd->add_option("--video", o->video, "Instead, write an animation of the whole run: FILE.mp4 or FILE.gif (needs ffmpeg)");
  cmd->add_option("--fps", o->fps, "Frames per second of the animation")->capture_default_str()->check(whole_number(1, 120));
  cmd->add_option("--every", o->every, "Draw every N-th step in the animation")->capture_default_str()->check(whole_number(1, 1000000));
  return [o] { return render(*o); };
}

}  // namespace entrap::app
