// The entrap command's "python" controller: a controller class written in
// Python, named in a scenario file (controller: {name: python, python:
// {module: ring, class: Ring, gain: 2}}) and run by every subcommand through
// an embedded interpreter (pybind11's embed), started when a scenario first
// names it. Built only with Python; without, one line says so.
#include "commands.hpp"
#include "entrap/controller.hpp"
#include "entrap/params.hpp"

#if defined(ENTRAP_EMBED_PYTHON)
#include <pybind11/embed.h>

#include <filesystem>
#include <mutex>

#include "bridge.hpp"
#endif

namespace entrap::app {

#if defined(ENTRAP_EMBED_PYTHON)
namespace {

namespace py = pybind11;

// The interpreter, started once and never finalised (Python objects may be
// freed until the process ends); the GIL is released for good after the
// start, so that any thread (compare's runs) takes it as it needs it. The
// package beside the command (build/python, or pip's site-packages) goes on sys.path, for classes that
// derive from entrap.Controller.
void start_interpreter() {
  static std::once_flag once;
  std::call_once(once, [] {
    py::initialize_interpreter(false);  // (entrap keeps its own Ctrl-C handling)
    {
      const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe").parent_path();
      py::list sys_path = py::module_::import("sys").attr("path");
      // (build/entrap beside build/python; site-packages/entrap/bin/entrap, pip's layout.)
      for (const auto& dir : {exe / "python", exe.parent_path().parent_path()})
        if (std::filesystem::exists(dir / "entrap" / "__init__.py")) sys_path.append(py::str(dir.string()));
    }
    new py::gil_scoped_release();  // (kept: the GIL stays free between calls)
  });
}

}  // namespace

void register_python_controller_entry() {
  register_controller({"python", "a controller written in Python (controller.python: {module, class, ...}; docs/reference/python.md)",
                       [](ParamReader& p, const Scene& scene) -> std::unique_ptr<Controller> {
                         start_interpreter();
                         py::gil_scoped_acquire gil;
                         return python_bridge::make_named_python_controller(p, scene);
                       }});
}
#else
void register_python_controller_entry() {
  register_controller(
      {"python", "a controller written in Python (not in this build)", [](ParamReader& p, const Scene&) -> std::unique_ptr<Controller> {
         p.fail("",
                "this entrap was built without Python (pybind11's embed, Debian's pybind11-dev and python3-dev): "
                "rebuild with them, or run the controller from the Python package (docs/reference/python.md)");
       }});
}
#endif

}  // namespace entrap::app
