// Embedding entrap: a controller of our own, registered under a name,
// named in a scenario string, raced against AGENT on the same targets, with
// the state read as it runs and the paper's indicators computed.
//
// Build against the installed package (examples/embed/CMakeLists.txt):
//   cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=PREFIX && cmake --build build-embed
// or with pkg-config:
//   g++ -std=c++20 main.cpp $(pkg-config --cflags --libs entrap)
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "entrap/entrap.hpp"

namespace {

// "pursuit": every agent heads for the nearest target at full speed and
// keeps `spacing` metres from its neighbours; a parameter block
// `controller.pursuit: {spacing: ...}` sets it.
class Pursuit : public entrap::Controller {
 public:
  explicit Pursuit(double spacing, double speed) : spacing_(spacing), speed_(speed) {}
  std::string_view name() const override { return "pursuit"; }
  double sensing_range() const override { return spacing_; }  // neighbours closer than this are seen
  entrap::Command command(const entrap::Observation& o, std::span<double>) const override {
    using entrap::Vec2;
    int best = -1;
    double best_d2 = 0.0;
    for (const auto& t : o.targets) {
      const double d2 = entrap::norm2(t.position - o.position);
      if (best < 0 || d2 < best_d2) best = t.id, best_d2 = d2;
    }
    Vec2 v{};
    if (best >= 0) v = entrap::unit_or(o.targets[best].position - o.position, {}) * speed_;
    for (const auto& nb : o.neighbours) v += entrap::unit_or(o.position - nb.position, {}) * speed_;
    return {entrap::clip_norm(v, speed_), best};
  }

 private:
  double spacing_, speed_;
};

const char* scene_text = R"(
name: embed-demo
steps: 300
arena: {width: 200, height: 200}
obstacles: [{circle: {center: [100, 100], radius: 12}}]
agents: {count: 16, region: {min: [5, 5], max: [60, 60]}}
targets: {count: 2, region: {min: [120, 120], max: [190, 190]}}
controller: {name: pursuit, pursuit: {spacing: 12}}
)";

}  // namespace

int main() {
  // Registered once; from now on scenario files may say `controller.name: pursuit`.
  entrap::register_controller({"pursuit", "head for the nearest target, keep a spacing",
                               [](entrap::ParamReader& p, const entrap::Scene& scene) -> std::unique_ptr<entrap::Controller> {
                                 const double spacing = p.number("spacing", 10.0, entrap::Range::positive());
                                 return std::make_unique<Pursuit>(spacing, scene.agent.v_limit);
                               }});
  try {
    // A bad parameter is rejected with the scenario's usual one-line error.
    entrap::parse_scenario(std::string(scene_text) + "\n", "bad.yaml", {"controller.pursuit.spacing=-1"});
    std::fprintf(stderr, "embed: a negative spacing was accepted\n");
    return 1;
  } catch (const entrap::ScenarioError& e) {
    std::printf("rejected as expected: %s\n", e.what());
  }

  const entrap::LoadedScenario mine = entrap::parse_scenario(scene_text, "embed.yaml");
  entrap::Simulation sim(mine.scene, 7);
  entrap::Indicators indicators(mine.indicators, sim.state().agent_count(), mine.scene->target_count());
  // Each state added during the step after it (with the step's pair census:
  // the closest pair and the collisions come at no extra cost), the last
  // one at the end; the same values as indicators.add(state) after each step.
  entrap::IndicatorFeed feed(sim, indicators);
  for (std::int64_t k = 0; k < mine.scene->steps; ++k) feed.step();
  feed.finish();
  const entrap::State& s = sim.state();
  const entrap::Vec2 p0 = s.position_of(0);
  std::printf("after %lld steps agent 0 is at (%.2f, %.2f), committed to target %d\n", static_cast<long long>(s.step), p0.x, p0.y,
              s.target_of(0));
  for (int i = 0; i < s.agent_count(); ++i)
    if (!mine.scene->is_free(s.position_of(i))) throw std::logic_error("an agent is inside an obstacle");

  // Pursuit against AGENT, the same targets on every seed, through the library's runner.
  const std::vector<entrap::LoadedScenario> both = {mine, entrap::parse_scenario(scene_text, "embed.yaml", {"controller.name=agent"})};
  const auto runs = entrap::run_many(both, 1, 8);
  const auto columns = entrap::compared_indicators(false);
  for (const auto& ic : entrap::compare_runs(*runs, 2, 8, columns)) {
    if (ic.column.key != "mean_sector_occupancy" && ic.column.key != "min_inter_agent_distance_m") continue;
    std::printf("%s: pursuit %.3f, agent %.3f\n", ic.column.key.c_str(), ic.aggregate[0] ? ic.aggregate[0]->mean : -1.0,
                ic.aggregate[1] ? ic.aggregate[1]->mean : -1.0);
  }
  std::printf("entrap %s: ok\n", entrap::version);
  return 0;
}
