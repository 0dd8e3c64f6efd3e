# scikit-build's half of pyproject.toml: CMake builds the core, the renderer,
# the _entrap module and the entrap command (entrap.sweep and entrap.tune run
# it), not the tests, benchmarks or C++ package, for the interpreter that
# runs the build, and installs them into the package (entrap/, entrap/bin/).
import sys

from skbuild import setup

setup(
    packages=["entrap"],
    package_dir={"": "python"},
    cmake_args=[
        "-DCMAKE_BUILD_TYPE=Release",
        "-DENTRAP_CLI=ON",
        "-DENTRAP_TESTS=OFF",
        "-DENTRAP_BENCH=OFF",
        "-DENTRAP_INSTALL=OFF",
        "-DENTRAP_MPI=OFF",
        "-DENTRAP_PYTHON=ON",
        "-DENTRAP_PYTHON_INSTALL_DIR=python/entrap",
        "-DPython3_EXECUTABLE=" + sys.executable,
    ],
    cmake_install_dir=".",
)
