// The Python module entrap._entrap (pybind11): scenarios, simulations with
// their state as numpy arrays, the indicators, runs and comparisons, and
// controllers written in Python. The package python/entrap wraps it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <limits>
#include <mutex>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "entrap/entrap.hpp"
#include "entrap/render/render.hpp"
#include "internal/thread_team.hpp"
#include "entrap/render/replay.hpp"
#include "bridge.hpp"

namespace py = pybind11;
using namespace entrap;
using python_bridge::array2;
using python_bridge::one_line;

namespace {

// ---------------------------------------------------------------- helpers

py::object to_python(const Json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// "key.path=value" overrides from a dict (values written as JSON, which is YAML).
std::vector<std::string> overrides_of(const py::object& set) {
  std::vector<std::string> out;
  if (set.is_none()) return out;
  const py::object dumps = py::module_::import("json").attr("dumps");
  for (const auto& item : py::dict(set))
    out.push_back(py::str(item.first).cast<std::string>() + "=" + dumps(item.second).cast<std::string>());
  return out;
}

// A built-in name, a file path, or a dict (JSON is YAML).
LoadedScenario load_any(const py::object& scenario, const std::vector<std::string>& sets) {
  if (py::isinstance<py::dict>(scenario)) {
    const std::string text = py::module_::import("json").attr("dumps")(scenario).cast<std::string>();
    return parse_scenario(text, "<dict>", sets);
  }
  return load_scenario(py::str(scenario).cast<std::string>(), sets);
}


// Registers a Python controller class: its `parameters` dict gives the
// keys of its scenario block (with their defaults and types); its instance,
// made as cls(params, scene_info), has `sensing_range`, optionally
// `count_radius`, and `commands(obs)`. The factories live in a Python dict
// (nothing Python is kept in C++ static storage).
void register_python_controller(const std::string& name, py::object cls, const std::string& summary) {
  py::module_ m = py::module_::import("entrap._entrap");
  py::dict factories = m.attr("_factories");
  if (factories.contains(py::str(name)) || find_controller(name))
    throw std::invalid_argument("a controller named '" + name + "' is already registered");
  factories[py::str(name)] = cls;
  register_controller({name, summary, [name](ParamReader& p, const Scene& scene) -> std::unique_ptr<Controller> {
                         py::gil_scoped_acquire gil;
                         py::object cls = py::module_::import("entrap._entrap").attr("_factories")[py::str(name)];
                         return python_bridge::make_python_controller(name, cls, p, scene);
                       }});
}

// ---------------------------------------------- actions from outside (env)

// The controller of entrap.env: every agent's command is the action the
// environment set for it before the step; each agent commits to its
// nearest target.
class ExternalController : public Controller {
 public:
  std::string_view name() const override { return "external"; }
  double sensing_range() const override { return 0.0; }
  Command command(const Observation& o, std::span<double>) const override {
    int best = -1;
    double best_d2 = 0.0;
    for (const TargetView& t : o.targets) {
      const double d2 = norm2(t.position - o.position);
      if (best < 0 || d2 < best_d2) best = t.id, best_d2 = d2;
    }
    const Vec2 a = static_cast<std::size_t>(o.id) < actions.size() ? actions[o.id] : Vec2{};
    return {a, best};
  }
  mutable std::vector<Vec2> actions;  // by agent id, m/step
};

void register_builtin_python_controllers() {
  if (find_controller("external")) return;
  register_controller({"external", "commands set from outside (entrap.env.ParallelEnv's actions)",
                       [](ParamReader& p, const Scene&) -> std::unique_ptr<Controller> {
                         p.finish();
                         return std::make_unique<ExternalController>();
                       }});
  // controller.name: python, as the entrap command reads it (a class by module and name).
  register_controller({"python", "a controller written in Python (controller.python: {module, class, ...})",
                       [](ParamReader& p, const Scene& scene) -> std::unique_ptr<Controller> {
                         py::gil_scoped_acquire gil;
                         return python_bridge::make_named_python_controller(p, scene);
                       }});
}

// ---------------------------------------------------------- a simulation

struct PySimulation {
  LoadedScenario scenario;
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<Indicators> indicators;

  PySimulation(LoadedScenario l, std::uint64_t seed, int threads) : scenario(std::move(l)) {
    // Python controllers are called on one thread.
    if (scenario.scene->controller->whole_step()) threads = 1;
    try {
      sim = std::make_unique<Simulation>(scenario.scene, seed, SimulationOptions{threads, NeighbourSearch::grid});
    } catch (const PlacementError& e) {
      throw scenario.located(e);
    }
    indicators = std::make_unique<Indicators>(scenario.indicators, sim->state().agent_count(), scenario.scene->target_count());
    indicators->add(sim->state());
    feed = std::make_unique<IndicatorFeed>(*sim, *indicators);
  }
  std::unique_ptr<IndicatorFeed> feed;  // (each state added during the next step, the last at the end of a call)

  // n steps, the indicators fed each state; the GIL released meanwhile.
  void step(std::int64_t n) {
    if (n < 0) throw std::invalid_argument("n: the number of steps must be zero or more, got " + std::to_string(n));
    py::gil_scoped_release free;
    for (std::int64_t k = 0; k < n; ++k) {
      const std::int64_t at = sim->state().step;
      try {
        feed->step();
      } catch (const std::exception& e) {
        throw std::runtime_error("step " + std::to_string(at) + ": " + e.what());
      }
    }
    feed->finish();
  }
};

// The state as copies in agent-id order: the step re-sorts its slots, so a
// view would be in slot order and change under the caller at the next step.
py::dict state_of(const State& s) {
  const int n = s.agent_count();
  const std::size_t nt = s.targets.size();
  py::array_t<double> pos = array2(n, 2), vel = array2(n, 2), tpos = array2(nt, 2), tvel = array2(nt, 2);
  py::array_t<long long> committed(n);
  auto P = pos.mutable_unchecked<2>();
  auto V = vel.mutable_unchecked<2>();
  auto C = committed.mutable_unchecked<1>();
  for (int i = 0; i < n; ++i) {
    const Vec2 p = s.position_of(i), v = s.velocity_of(i);
    P(i, 0) = p.x;
    P(i, 1) = p.y;
    V(i, 0) = v.x;
    V(i, 1) = v.y;
    C(i) = s.target_of(i);
  }
  auto TP = tpos.mutable_unchecked<2>();
  auto TV = tvel.mutable_unchecked<2>();
  for (std::size_t t = 0; t < nt; ++t) {
    TP(t, 0) = s.targets[t].position.x;
    TP(t, 1) = s.targets[t].position.y;
    TV(t, 0) = s.targets[t].velocity.x;
    TV(t, 1) = s.targets[t].velocity.y;
  }
  py::dict d;
  d["step"] = s.step;
  d["positions"] = pos;
  d["velocities"] = vel;
  d["committed"] = committed;
  d["targets"] = tpos;
  d["target_velocities"] = tvel;
  return d;
}

// ------------------------------------------------- a batch of environments

// entrap.env.VectorEnv's engine: B simulations of one scenario, each with
// its own external controller, stepped together on OpenMP threads with the
// GIL released. Each env is what ParallelEnv is, bit for bit: the same
// observations, rewards, terminations and truncations for the same seed
// and actions. An env that ends is reset in the same call (its final
// observation kept apart), with the seed seed + b + B * episode.
struct PyVectorSim {
  LoadedScenario base;
  int B = 0, n = 0, nt = 0;
  std::int64_t max_steps = 0;
  double penalty = 0.1;
  int threads = 0;
  std::vector<std::unique_ptr<PySimulation>> envs;
  std::vector<std::int64_t> episode;  // per env: episodes begun
  std::uint64_t seed = 0;
  std::unique_ptr<ThreadTeam> pool;  // entrap's own team (waits spin briefly, then sleep)

  PyVectorSim(LoadedScenario l, int num_envs, std::int64_t steps, double collision_penalty, int thread_count)
      : base(std::move(l)), B(num_envs), max_steps(steps), penalty(collision_penalty), threads(thread_count) {
    if (B < 1) throw std::invalid_argument("num_envs: must be 1 or more, got " + std::to_string(B));
    if (threads < 0) throw std::invalid_argument("threads: must be zero (every core) or more, got " + std::to_string(threads));
    envs.resize(B);
    episode.assign(B, 0);
    pool = std::make_unique<ThreadTeam>(std::min(team(), B));
  }
  // body(b) for every env, on the team's threads, envs handed out one at a time.
  template <class Body>
  void each_env(Body&& body) {
    std::atomic<int> next{0};
    pool->run(pool->size(), [&](int, int) {
      for (int b; (b = next.fetch_add(1, std::memory_order_relaxed)) < B;) {
        try {
          body(b);
        } catch (...) {
          note(std::current_exception());
        }
      }
    });
  }
  // Env b's next episode (its own scene copy: the external controller holds its actions).
  void start(int b) {
    auto scene = std::make_shared<Scene>(*base.scene);
    scene->controller = std::make_shared<ExternalController>();
    scene->finalize();
    // (All but the resolved scenario, which an env never reads: kept once, in `base`.)
    LoadedScenario l{scene, Json(), base.indicators, base.source, base.where};
    envs[b] = std::make_unique<PySimulation>(std::move(l), seed + static_cast<std::uint64_t>(b) + static_cast<std::uint64_t>(B) * episode[b], 1);
    ++episode[b];
  }
  int team() const { return threads > 0 ? threads : resolve_threads(0); }
  // The first error of the envs' loop, rethrown after it on the calling thread.
  std::exception_ptr failure;
  std::mutex failure_lock;
  void note(std::exception_ptr e) {
    const std::lock_guard<std::mutex> hold(failure_lock);
    if (!failure) failure = e;
  }
  void rethrow() {
    if (!failure) return;
    std::exception_ptr e = failure;
    failure = nullptr;
    std::rethrow_exception(e);
  }
  void reset(std::uint64_t s) {
    seed = s;
    std::fill(episode.begin(), episode.end(), 0);
    {
      py::gil_scoped_release free;
      each_env([&](int b) { start(b); });
    }
    rethrow();
    n = envs[0]->sim->state().agent_count();
    nt = static_cast<int>(envs[0]->sim->state().targets.size());
  }
  // Env b's observations into out (n x 6): position, velocity, offset to the nearest target.
  void observe(int b, double* out) const {
    const State& s = envs[b]->sim->state();
    for (int i = 0; i < n; ++i) {
      const Vec2 p = s.position_of(i), v = s.velocity_of(i);
      int best = 0;
      double best_d2 = std::numeric_limits<double>::infinity();
      for (int t = 0; t < nt; ++t) {
        const double dx = s.targets[t].position.x - p.x, dy = s.targets[t].position.y - p.y;
        const double d2 = dx * dx + dy * dy;
        if (d2 < best_d2) best = t, best_d2 = d2;
      }
      double* o = out + static_cast<std::size_t>(i) * 6;
      o[0] = p.x, o[1] = p.y, o[2] = v.x, o[3] = v.y;
      o[4] = nt > 0 ? s.targets[best].position.x - p.x : 0.0;
      o[5] = nt > 0 ? s.targets[best].position.y - p.y : 0.0;
    }
  }
  py::array_t<double> observations() const {
    py::array_t<double> obs({py::ssize_t{B}, py::ssize_t{n}, py::ssize_t{6}});
    double* d = obs.mutable_data();
    for (int b = 0; b < B; ++b) observe(b, d + static_cast<std::size_t>(b) * n * 6);
    return obs;
  }
  py::tuple step(py::array_t<double, py::array::c_style | py::array::forcecast> actions) {
    if (actions.ndim() != 3 || actions.shape(0) != B || actions.shape(1) != n || actions.shape(2) != 2)
      throw std::invalid_argument("actions must have shape (" + std::to_string(B) + ", " + std::to_string(n) + ", 2)");
    py::array_t<double> obs({py::ssize_t{B}, py::ssize_t{n}, py::ssize_t{6}}), final_obs({py::ssize_t{B}, py::ssize_t{n}, py::ssize_t{6}});
    py::array_t<double> reward(B);
    py::array_t<bool> term(B), trunc(B);
    const double* a = actions.data();
    double *o = obs.mutable_data(), *f = final_obs.mutable_data(), *r = reward.mutable_data();
    bool *te = term.mutable_data(), *tr = trunc.mutable_data();
    {
      py::gil_scoped_release free;
      each_env([&](int b) {
        PySimulation& e = *envs[b];
        auto* ext = static_cast<const ExternalController*>(e.scenario.scene->controller.get());
        ext->actions.resize(n);
        const double* ab = a + static_cast<std::size_t>(b) * n * 2;
        for (int i = 0; i < n; ++i) ext->actions[i] = {ab[2 * i], ab[2 * i + 1]};
        e.feed->step();
        e.feed->finish();
        const StepIndicators& ind = e.indicators->last();
        const int sectors = e.scenario.indicators.sectors;
        double occupied = 0.0;
        bool all = true;
        for (int t = 0; t < nt; ++t) {
          occupied += ind.occupied[t];
          all = all && ind.occupied[t] == sectors;
        }
        r[b] = occupied / (static_cast<double>(sectors) * nt) - penalty * ind.collisions;
        const bool truncated = e.sim->state().step >= max_steps;
        te[b] = all;
        tr[b] = truncated && !all;
        double* ob = o + static_cast<std::size_t>(b) * n * 6;
        double* fb = f + static_cast<std::size_t>(b) * n * 6;
        if (all || truncated) {
          observe(b, fb);
          start(b);
        } else {
          std::fill(fb, fb + static_cast<std::size_t>(n) * 6, std::numeric_limits<double>::quiet_NaN());
        }
        observe(b, ob);
      });
    }
    rethrow();
    return py::make_tuple(obs, reward, term, trunc, final_obs);
  }
  py::array_t<std::int64_t> steps() const {
    py::array_t<std::int64_t> out(B);
    for (int b = 0; b < B; ++b) out.mutable_data()[b] = envs[b]->sim->state().step;
    return out;
  }
};

py::object metrics_of(const PySimulation& ps) { return to_python(metrics_json(*ps.indicators, ps.sim->state())); }

// The last step's indicators (for the environment's reward).
py::dict step_indicators(const PySimulation& ps) {
  const StepIndicators& s = ps.indicators->last();
  py::dict d;
  d["step"] = s.step;
  d["near"] = s.near;
  d["committed"] = s.committed;
  d["occupied"] = s.occupied;
  d["min_distance"] = s.min_distance;
  d["collisions"] = s.collisions;
  d["sectors"] = ps.scenario.indicators.sectors;
  return d;
}

}  // namespace

// entrap.run: one whole run, its metrics and (trace) its states as numpy arrays.
py::dict py_run(const py::object& scenario, py::object seed, py::object set, bool trace) {
  LoadedScenario l = load_any(scenario, overrides_of(set));
  const std::uint64_t s = seed.is_none() ? l.scene->seed : seed.cast<std::uint64_t>();
  PySimulation ps(std::move(l), s, 1);
  const std::int64_t steps = ps.scenario.scene->steps;
  const int n = ps.sim->state().agent_count(), nt = ps.scenario.scene->target_count();
  std::vector<double> xs, vs, ts;
  std::vector<long long> cs;
  auto record = [&](const State& st) {
    for (int i = 0; i < n; ++i) {
      const Vec2 p = st.position_of(i), v = st.velocity_of(i);
      xs.insert(xs.end(), {p.x, p.y});
      vs.insert(vs.end(), {v.x, v.y});
      cs.push_back(st.target_of(i));
    }
    for (const auto& t : st.targets) ts.insert(ts.end(), {t.position.x, t.position.y});
  };
  {
    py::gil_scoped_release free;
    if (trace) record(ps.sim->state());
    for (std::int64_t k = 0; k < steps; ++k) {
      try {
        ps.feed->step();
      } catch (const std::exception& e) {
        throw std::runtime_error("step " + std::to_string(k) + ": " + e.what());
      }
      if (trace) record(ps.sim->state());
    }
    ps.feed->finish();
  }
  py::dict out;
  out["metrics"] = metrics_of(ps);
  out["hash"] = state_hash(ps.sim->state());
  out["seed"] = s;
  out["scenario"] = to_python(ps.scenario.resolved);
  if (trace) {
    const auto rows = static_cast<py::ssize_t>(steps + 1);
    py::array_t<double> X({rows, static_cast<py::ssize_t>(n), py::ssize_t{2}}), V({rows, static_cast<py::ssize_t>(n), py::ssize_t{2}}),
        T({rows, static_cast<py::ssize_t>(nt), py::ssize_t{2}});
    py::array_t<long long> C({rows, static_cast<py::ssize_t>(n)});
    std::copy(xs.begin(), xs.end(), X.mutable_data());
    std::copy(vs.begin(), vs.end(), V.mutable_data());
    std::copy(ts.begin(), ts.end(), T.mutable_data());
    std::copy(cs.begin(), cs.end(), C.mutable_data());
    out["trace"] = py::dict(py::arg("positions") = X, py::arg("velocities") = V, py::arg("committed") = C, py::arg("targets") = T);
  }
  return out;
}

// entrap.compare: controllers over seeds, the runs and their statistics as dicts.
py::object py_compare(const py::object& scenario, std::vector<std::string> controllers, std::int64_t seeds, std::int64_t first_seed,
                      py::object set, int threads) {
  if (controllers.empty()) throw std::invalid_argument("controllers: name at least one controller");
  if (seeds < 1) throw std::invalid_argument("seeds: must be a whole number of at least 1, got " + std::to_string(seeds));
  if (first_seed < 0) throw std::invalid_argument("first_seed: must be zero or more, got " + std::to_string(first_seed));
  if (threads < 0) throw std::invalid_argument("threads: must be zero (every core) or more, got " + std::to_string(threads));
  for (size_t i = 0; i < controllers.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (controllers[i] == controllers[j])
        throw std::invalid_argument("controllers: names '" + controllers[i] + "' twice; give each controller once");
  // "grn:agents.a_max" keys apply to one controller, as with the CLI's --set.
  std::vector<LoadedScenario> scenes;
  for (const auto& name : controllers) {
    py::dict mine;
    if (!set.is_none())
      for (const auto& item : py::dict(set)) {
        const std::string key = py::str(item.first);
        const size_t colon = key.find(':');
        if (colon == std::string::npos)
          mine[py::str(key)] = item.second;
        else if (key.substr(0, colon) == name)
          mine[py::str(key.substr(colon + 1))] = item.second;
      }
    mine["controller.name"] = py::str(name);
    scenes.push_back(load_any(scenario, overrides_of(mine)));
  }
  bool python = false;
  for (const auto& l : scenes) python = python || l.scene->controller->whole_step();
  std::vector<Json> runs;
  {
    py::gil_scoped_release free;
    ManyRunsOptions o;
    o.threads = python ? 1 : threads;
    runs = *run_many(scenes, first_seed, seeds, o);
  }
  const auto columns = compared_indicators(scenes[0].scene->control_period > 0.0);
  Json out;
  out["controllers"] = controllers;
  out["seeds"] = {first_seed, first_seed + seeds - 1};
  out["runs"] = Json::array();
  for (std::size_t j = 0; j < runs.size(); ++j) {
    Json r = runs[j];
    r["controller"] = controllers[j / seeds];
    r["seed"] = first_seed + static_cast<std::int64_t>(j) % seeds;
    out["runs"].push_back(r);
  }
  for (const auto& ic : compare_runs(runs, static_cast<int>(controllers.size()), seeds, columns)) {
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      Json a = {{"runs_with_value", ic.values[c].size()}};
      if (ic.aggregate[c]) {
        a["mean"] = ic.aggregate[c]->mean;
        a["median"] = ic.aggregate[c]->median;
        a["ci95"] = {ic.aggregate[c]->ci95.lo, ic.aggregate[c]->ci95.hi};
      }
      out["aggregate"][ic.column.key][controllers[c]] = a;
    }
    for (const auto& t : ic.tests)
      out["tests"][ic.column.key][controllers[t.a] + " vs " + controllers[t.b]] = {{"u", t.result.u}, {"z", t.result.z}, {"p", t.result.p}};
  }
  return to_python(out);
}

// entrap.write_replay: a run kept in memory, written as a replay page.
void py_write_replay(const py::object& scenario, py::object seed, py::object set, const std::string& path) {
  LoadedScenario l = load_any(scenario, overrides_of(set));
  const std::uint64_t s = seed.is_none() ? l.scene->seed : seed.cast<std::uint64_t>();
  PySimulation ps(l, s, 1);
  RunRecord record{l.scene, l.indicators, {ps.sim->state()}};
  {
    py::gil_scoped_release free;
    for (std::int64_t k = 0; k < l.scene->steps; ++k) {
      ps.sim->step();
      record.states.push_back(ps.sim->state());
    }
    write_replay(record, path);
  }
}

PYBIND11_MODULE(_entrap, m) {
  m.doc() = "entrap: adaptive grouping entrapping of multiple targets by swarms (C++ core)";
  m.attr("__version__") = entrap::version;
  m.attr("_factories") = py::dict();
  register_builtin_python_controllers();
  py::register_exception<ScenarioError>(m, "ScenarioError", PyExc_ValueError);

  py::class_<PySimulation>(m, "Simulation", "One run: a scene, its state, the indicators so far")
      .def(py::init([](const py::object& scenario, py::object seed, py::object set, int threads) {
             LoadedScenario l = load_any(scenario, overrides_of(set));
             const std::uint64_t s = seed.is_none() ? l.scene->seed : seed.cast<std::uint64_t>();
             return std::make_unique<PySimulation>(std::move(l), s, threads);
           }),
           py::arg("scenario") = "paper-two-targets", py::arg("seed") = py::none(), py::arg("set") = py::none(), py::arg("threads") = 1)
      .def("step", &PySimulation::step, py::arg("n") = 1, "Advance n steps (the GIL released meanwhile)")
      .def_property_readonly(
          "state", [](const PySimulation& p) { return state_of(p.sim->state()); }, "The state as numpy arrays (copies, in agent-id order)")
      .def_property_readonly("step_count", [](const PySimulation& p) { return p.sim->state().step; })
      .def_property_readonly(
          "steps", [](const PySimulation& p) { return p.scenario.scene->steps; }, "The scenario's run length")
      .def_property_readonly("seed", [](const PySimulation& p) { return p.sim->state().seed; })
      .def_property_readonly(
          "scenario", [](const PySimulation& p) { return to_python(p.scenario.resolved); },
          "The resolved scenario (every default filled in)")
      .def_property_readonly(
          "hash", [](const PySimulation& p) { return state_hash(p.sim->state()); }, "The state hash (as run.json's)")
      .def("metrics", &metrics_of, "The indicators so far, as metrics.json holds them")
      .def(
          "render_rgb",
          [](const PySimulation& p, int width) {
            if (width < 16 || width > 10000) throw std::invalid_argument("width: from 16 to 10000 pixels, got " + std::to_string(width));
            RunRecord record{p.scenario.scene, p.scenario.indicators, {p.sim->state()}};
            RenderOptions o;
            o.panel_width = width;
            o.trail = 0;
            RgbImage image;
            {
              py::gil_scoped_release free;
              image = render_rgb(record, o);
            }
            py::array_t<std::uint8_t> out({py::ssize_t{image.height}, py::ssize_t{image.width}, py::ssize_t{3}});
            std::copy(image.rgb.begin(), image.rgb.end(), out.mutable_data());
            return out;
          },
          py::arg("width") = 600, "The current state drawn as entrap render draws it: (height, width, 3) uint8, rows top to bottom")
      .def("last_indicators", &step_indicators, "The per-step indicators of the last step")
      .def(
          "set_actions",
          [](PySimulation& p, py::array_t<double, py::array::c_style | py::array::forcecast> a) {
            auto* ext = dynamic_cast<const ExternalController*>(p.scenario.scene->controller.get());
            if (!ext) throw std::invalid_argument("set_actions needs controller.name: external");
            const int n = p.sim->state().agent_count();
            if (a.ndim() != 2 || a.shape(0) != n || a.shape(1) != 2)
              throw std::invalid_argument("actions must have shape (" + std::to_string(n) + ", 2)");
            auto A = a.unchecked<2>();
            ext->actions.resize(n);
            for (int i = 0; i < n; ++i) ext->actions[i] = {A(i, 0), A(i, 1)};
          },
          py::arg("actions"), "The next step's desired velocities by agent id (the external controller)");

  py::class_<PyVectorSim>(m, "_VectorSim")
      .def(py::init([](const py::object& scenario, py::object set, int num_envs, py::object max_steps, double penalty, int threads) {
             std::vector<std::string> o = overrides_of(set);
             o.push_back("controller.name=external");
             LoadedScenario l = load_any(scenario, o);
             const std::int64_t steps = max_steps.is_none() ? l.scene->steps : max_steps.cast<std::int64_t>();
             return std::make_unique<PyVectorSim>(std::move(l), num_envs, steps, penalty, threads);
           }),
           py::arg("scenario"), py::arg("set"), py::arg("num_envs"), py::arg("max_steps"), py::arg("collision_penalty"),
           py::arg("threads"))
      .def("reset", &PyVectorSim::reset, py::arg("seed"))
      .def("observations", &PyVectorSim::observations)
      .def("step", &PyVectorSim::step, py::arg("actions"))
      .def("steps", &PyVectorSim::steps)
      .def_readonly("agents", &PyVectorSim::n)
      .def_readonly("max_steps", &PyVectorSim::max_steps)
      .def_property_readonly("v_limit", [](const PyVectorSim& v) { return v.base.scene->agent.v_limit; })
      .def_property_readonly("arena",
                             [](const PyVectorSim& v) { return py::make_tuple(v.base.scene->arena.width, v.base.scene->arena.height); });

  m.def("_run", &py_run, py::arg("scenario"), py::arg("seed") = py::none(), py::arg("set") = py::none(), py::arg("trace") = false);

  m.def("_compare", &py_compare, py::arg("scenario"), py::arg("controllers"), py::arg("seeds") = 20, py::arg("first_seed") = 1,
        py::arg("set") = py::none(), py::arg("threads") = 0);

  m.def("_write_replay", &py_write_replay, py::arg("scenario"), py::arg("seed"), py::arg("set"), py::arg("path"));
  m.def("_register", &register_python_controller, py::arg("name"), py::arg("cls"), py::arg("summary") = "a controller written in Python");
  m.def("controllers", [] {
    std::vector<std::pair<std::string, std::string>> out;
    for (const auto& e : controller_registry()) out.emplace_back(e.name, e.summary);
    return out;
  });
  // (A scenario resolved with overlays: load_model reads a model file so.)
  m.def(
      "_resolved",
      [](const std::string& scenario, const std::vector<std::string>& overlays) {
        return to_python(load_scenario(scenario, {}, overlays).resolved);
      },
      py::arg("scenario"), py::arg("overlays"));
  m.def("builtin_scenarios", [] {
    std::vector<std::string> out;
    for (const auto& b : builtin_scenarios()) out.push_back(b.name);
    return out;
  });
}
