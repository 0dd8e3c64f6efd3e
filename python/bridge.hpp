// Controllers written in Python, shared by the Python module (entrap._entrap,
// python/entrap_py.cpp) and the entrap command's embedded interpreter
// (app/python_controllers.cpp): the C++ Controller that calls a Python
// object's commands(obs) once per step, and the factory that reads the
// class's parameters from its scenario block.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "entrap/controller.hpp"
#include "entrap/params.hpp"
#include "entrap/scene.hpp"

// (Hidden, as pybind11's own types are.)
#pragma GCC visibility push(hidden)

namespace entrap::python_bridge {

namespace py = pybind11;

inline py::array_t<double> array2(std::size_t rows, std::size_t cols) {
  return py::array_t<double>(std::vector<py::ssize_t>{static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)});
}

// A Python exception in one line: the exception, and where in the Python
// code it rose (the innermost frame of pybind11's traceback).
inline std::string one_line(const py::error_already_set& e) {
  std::string m = e.what();
  const size_t at = m.find("\n\nAt:\n");
  if (at == std::string::npos) return m;
  const size_t from = m.find_first_not_of(' ', at + 7), to = m.find('\n', from);
  const std::string where = " (at " + m.substr(from, to == std::string::npos ? std::string::npos : to - from) + ")";
  m.resize(at);
  return m + where;
}

// A controller whose commands come from a Python object's
// `commands(obs)`, called once per step with every agent (whole_step()).
class PyController : public Controller {
 public:
  PyController(std::string name, py::object impl, double range, double count_radius)
      : name_(std::move(name)), impl_(std::move(impl)), range_(range), count_radius_(count_radius) {}
  ~PyController() override {
    py::gil_scoped_acquire gil;
    impl_ = py::object();
  }
  std::string_view name() const override { return name_; }
  double sensing_range() const override { return range_; }
  double count_radius() const override { return count_radius_; }
  bool whole_step() const override { return true; }
  Command command(const Observation& obs, std::span<double> next_memory) const override {
    Command out;
    commands(std::span<const Observation>(&obs, 1), next_memory, std::span<Command>(&out, 1));
    return out;
  }
  void commands(std::span<const Observation> batch, std::span<double>, std::span<Command> out) const override {
    py::gil_scoped_acquire gil;
    const std::size_t n = batch.size();
    try {
      py::object ns = observations(batch);
      const py::object result = impl_.attr("commands")(ns);
      if (!py::isinstance<py::tuple>(result) || py::len(result) != 2)
        throw std::runtime_error("commands() must return a tuple (velocities, targets)");
      const auto v = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(result[py::int_(0)]);
      const auto t = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(result[py::int_(1)]);
      const std::string want = "velocities of shape (" + std::to_string(n) + ", 2) and targets of shape (" + std::to_string(n) + ",)";
      if (!v || v.ndim() != 2 || v.shape(0) != static_cast<py::ssize_t>(n) || v.shape(1) != 2 || !t || t.ndim() != 1 ||
          t.shape(0) != static_cast<py::ssize_t>(n))
        throw std::runtime_error("commands() must return " + want + ", got " + py::repr(result).cast<std::string>().substr(0, 200));
      const auto vv = v.unchecked<2>();
      const auto tt = t.unchecked<1>();
      for (std::size_t i = 0; i < n; ++i) out[i] = {{vv(i, 0), vv(i, 1)}, static_cast<std::int32_t>(tt(i))};
    } catch (py::error_already_set& e) {
      throw std::runtime_error("controller '" + name_ + "': " + one_line(e));
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      if (m.rfind("controller '", 0) == 0) throw;
      throw std::runtime_error("controller '" + name_ + "': " + m);
    }
  }

 private:
  // The step's observations as flat numpy arrays (neighbours in CSR form).
  static py::object observations(std::span<const Observation> batch) {
    const std::size_t n = batch.size();
    std::size_t m = 0;
    for (const auto& o : batch) m += o.neighbours.size();
    const std::size_t nt = n ? batch[0].targets.size() : 0;
    py::array_t<long long> ids(n), committed(n), nb_start(n + 1), nb_ids(m), nb_committed(m), t_committed(nt), t_nearby(nt), t_ids(nt);
    py::array_t<double> pos = array2(n, 2), vel = array2(n, 2), nb_pos = array2(m, 2), nb_vel = array2(m, 2), t_pos = array2(nt, 2),
                        t_vel = array2(nt, 2), t_priority(nt);
    auto I = ids.mutable_unchecked<1>();
    auto C = committed.mutable_unchecked<1>();
    auto S = nb_start.mutable_unchecked<1>();
    auto NI = nb_ids.mutable_unchecked<1>();
    auto NC = nb_committed.mutable_unchecked<1>();
    auto P = pos.mutable_unchecked<2>();
    auto V = vel.mutable_unchecked<2>();
    auto NP = nb_pos.mutable_unchecked<2>();
    auto NV = nb_vel.mutable_unchecked<2>();
    std::size_t at = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Observation& o = batch[i];
      I(i) = o.id;
      C(i) = o.target;
      P(i, 0) = o.position.x;
      P(i, 1) = o.position.y;
      V(i, 0) = o.velocity.x;
      V(i, 1) = o.velocity.y;
      S(i) = static_cast<long long>(at);
      for (const NeighbourView& nb : o.neighbours) {
        NI(at) = nb.id;
        NC(at) = nb.target;
        NP(at, 0) = nb.position.x;
        NP(at, 1) = nb.position.y;
        NV(at, 0) = nb.velocity.x;
        NV(at, 1) = nb.velocity.y;
        ++at;
      }
    }
    S(n) = static_cast<long long>(at);
    auto TP = t_pos.mutable_unchecked<2>();
    auto TV = t_vel.mutable_unchecked<2>();
    auto TC = t_committed.mutable_unchecked<1>();
    auto TN = t_nearby.mutable_unchecked<1>();
    auto TR = t_priority.mutable_unchecked<1>();
    auto TI = t_ids.mutable_unchecked<1>();
    for (std::size_t t = 0; t < nt; ++t) {
      const TargetView& tv = batch[0].targets[t];
      TP(t, 0) = tv.position.x;
      TP(t, 1) = tv.position.y;
      TV(t, 0) = tv.velocity.x;
      TV(t, 1) = tv.velocity.y;
      TC(t) = tv.committed;
      TN(t) = tv.nearby;
      TR(t) = tv.priority;
      TI(t) = tv.id;
    }
    const Scene* scene = n ? batch[0].scene : nullptr;
    return py::module_::import("types").attr("SimpleNamespace")(
        py::arg("ids") = ids, py::arg("positions") = pos, py::arg("velocities") = vel, py::arg("committed") = committed,
        py::arg("nb_start") = nb_start, py::arg("nb_ids") = nb_ids, py::arg("nb_positions") = nb_pos, py::arg("nb_velocities") = nb_vel,
        py::arg("nb_committed") = nb_committed, py::arg("target_positions") = t_pos, py::arg("target_velocities") = t_vel,
        py::arg("target_committed") = t_committed, py::arg("target_nearby") = t_nearby, py::arg("target_priority") = t_priority,
        py::arg("target_ids") = t_ids,
        py::arg("arena") = scene ? py::make_tuple(scene->arena.width, scene->arena.height) : py::make_tuple(0.0, 0.0),
        py::arg("v_limit") = scene ? scene->agent.v_limit : 0.0);
  }

  std::string name_;
  py::object impl_;
  double range_, count_radius_;
};

// The controller of Python class `cls` for `scene`, named `name`: the
// class's `parameters` (their defaults' types: bool, int, float, str) read
// from `p`, its instance made as cls(params, scene_info). Call with the GIL.
inline std::unique_ptr<Controller> make_python_controller(const std::string& name, py::object cls, ParamReader& p, const Scene& scene) {
  py::dict params;
  if (py::hasattr(cls, "parameters")) {
    for (const auto& item : py::dict(cls.attr("parameters"))) {
      const std::string key = py::str(item.first);
      const py::handle def = item.second;
      if (py::isinstance<py::bool_>(def))
        params[py::str(key)] = p.boolean(key, def.cast<bool>());
      else if (py::isinstance<py::int_>(def))
        params[py::str(key)] =
            p.integer(key, def.cast<std::int64_t>(), -(std::int64_t{1} << 53), std::int64_t{1} << 53);
      else if (py::isinstance<py::float_>(def))
        params[py::str(key)] = p.number(key, def.cast<double>(), Range::any());
      else
        params[py::str(key)] = p.text(key, py::str(def).cast<std::string>());
    }
  }
  p.finish();
  py::dict info;
  info["v_limit"] = scene.agent.v_limit;
  info["a_max"] = scene.agent.a_max;
  info["arena"] = py::make_tuple(scene.arena.width, scene.arena.height);
  info["agents"] = scene.agent_count();
  info["targets"] = scene.target_count();
  py::object impl;
  try {
    impl = cls(params, info);
  } catch (py::error_already_set& e) {
    p.fail("", "the controller could not be made: " + one_line(e));
  }
  const double range = py::hasattr(impl, "sensing_range") ? impl.attr("sensing_range").cast<double>() : 0.0;
  const double count = py::hasattr(impl, "count_radius") ? impl.attr("count_radius").cast<double>() : 0.0;
  return std::make_unique<PyController>(name, impl, range, count);
}

// The controller of `controller.name: python`: the class `class` of the
// module `module` (imported with `path`, default ".", first on sys.path),
// its parameters read from the same block (controller.python). Call with
// the GIL.
inline std::unique_ptr<Controller> make_named_python_controller(ParamReader& p, const Scene& scene) {
  const std::string module = p.text("module", "");
  const std::string cls_name = p.text("class", "");
  const std::string path = p.text("path", ".");
  if (module.empty()) p.fail("module", "name the Python module that holds the controller class (for example module: ring)");
  if (cls_name.empty()) p.fail("class", "name the controller class of module '" + module + "' (for example class: Ring)");
  py::module_ sys = py::module_::import("sys");
  const std::string where = py::module_::import("os.path").attr("abspath")(path).cast<std::string>();
  py::list sys_path = sys.attr("path");
  if (!sys_path.contains(py::str(where))) sys_path.insert(0, py::str(where));
  py::object mod;
  try {
    mod = py::module_::import(module.c_str());
  } catch (py::error_already_set& e) {
    p.fail("module", "cannot import '" + module + "' (from " + where + " and sys.path): " + one_line(e));
  }
  if (!py::hasattr(mod, cls_name.c_str())) p.fail("class", "module '" + module + "' has no '" + cls_name + "'");
  return make_python_controller(module + "." + cls_name, mod.attr(cls_name.c_str()), p, scene);
}

}  // namespace entrap::python_bridge

#pragma GCC visibility pop
