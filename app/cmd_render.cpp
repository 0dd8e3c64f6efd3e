#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "entrap/render.hpp"

namespace entrap::app {

namespace {

struct RenderCommand {
  std::string dir;
  std::string steps;  // "0,14,240,266"
  int trail = 30;
  int width = 600;
  std::string name;
};

int render(const RenderCommand& o) {
  namespace fs = std::filesystem;
  RenderOptions ro;
  ro.trail = o.trail;
  ro.panel_width = o.width;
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
  for (const auto k : ro.steps)
    if (k > run.states.back().step)
      throw ScenarioError("--steps", 0, 0, "", "step " + std::to_string(k) + " is not in the run (steps 0 to " +
                                                   std::to_string(run.states.back().step) + ")");
  std::string name = o.name;
  if (name.empty()) {
    name = ro.steps.empty() ? "snapshot" : "snapshots";
    for (const auto k : ro.steps) name += "-" + std::to_string(k);
  }
  // Written under temporary names, then renamed: no half-written picture.
  for (const char* ext : {".png", ".svg"}) {
    const fs::path final_path = fs::path(o.dir) / (name + ext);
    const fs::path tmp = fs::path(o.dir) / ("." + name + ext + ".tmp");
    if (std::string(ext) == ".png") render_png(run, ro, tmp);
    else render_svg(run, ro, tmp);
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
  cmd->add_option("--trail", o->trail, "Steps of trail behind each agent")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--width", o->width, "Pixels per panel")->capture_default_str()->check(CLI::Range(100, 10000));
  cmd->add_option("--name", o->name, "File name without extension (default: snapshot or snapshots-STEPS)");
  return [o] { return render(*o); };
}

}  // namespace entrap::app
