#!/usr/bin/env bash
# The Python package as Python users install it, each way imported and run
# from outside the source tree:
#   1. pip install into a venv (pip install --no-build-isolation .);
#   2. a wheel (python3 -m build --wheel --no-isolation) installed into a
#      second venv;
#   3. cmake --install of a build (the module beside the C++ package).
# And the one-line errors of a Python that cannot load it.
# Usage: tests/python_package.sh [BUILD_DIR]   (BUILD_DIR: a configured build, default build/)
set -euo pipefail
cd "$(dirname "$0")/.."
src=$PWD
build=${1:-build}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
py=/usr/bin/python3
check() {  # check PYTHON: imports entrap from the install, runs a short run, compares with the command's bytes
  (cd "$work" && "$1" - <<'PY'
import os, sys
import entrap
assert not entrap.__file__.startswith(os.environ["SRC"]), entrap.__file__
r = entrap.run("paper-two-targets", seed=3, set={"steps": 40})
assert r.metrics["steps"] == 40, r.metrics
if os.environ.get("WITH_COMMAND"):
    # pip's package carries the command: sweep runs it from the package.
    prog = entrap.entrap_program()
    assert prog.startswith(os.path.dirname(entrap.__file__)), prog
    s = entrap.sweep(vary={"agents.count": [6]}, controllers=["agent"], seeds=1, steps=20, out="sweep-" + os.path.basename(sys.prefix))
    assert len(s.runs) == 1
print("python_package: %s imports entrap %s from %s" % (sys.executable, entrap.__version__, os.path.dirname(entrap.__file__)))
PY
  )
}
export SRC=$src
# Offline: pip asks no index and checks for no newer pip.
export PIP_NO_INDEX=1 PIP_DISABLE_PIP_VERSION_CHECK=1
rm -rf _skbuild
# 1. pip into a venv that sees Debian's numpy, setuptools and scikit-build.
$py -m venv --system-site-packages "$work/v1"
"$work/v1/bin/pip" install -q --no-build-isolation --no-deps . >"$work/pip.log" 2>&1 || { cat "$work/pip.log"; exit 1; }
WITH_COMMAND=1 check "$work/v1/bin/python"
# 2. a wheel, installed into a second venv.
$py -m build --wheel --no-isolation --outdir "$work/dist" . >"$work/build.log" 2>&1 || { tail -30 "$work/build.log"; exit 1; }
$py -m venv --system-site-packages "$work/v2"
"$work/v2/bin/pip" install -q --no-deps "$work"/dist/entrap-*.whl
WITH_COMMAND=1 check "$work/v2/bin/python"
rm -rf _skbuild entrap.egg-info python/entrap.egg-info
# 3. cmake --install: the module under the prefix's site-packages.
cmake --install "$build" --component python --prefix "$work/prefix" >/dev/null
site=$(ls -d "$work"/prefix/lib/python3*/site-packages)
PYTHONPATH=$site check $py
# 4. A venv without numpy gets one line that says what to do.
$py -m venv "$work/bare"
out=$(cd "$work" && PYTHONPATH=$site "$work/bare/bin/python" -c "import entrap" 2>&1 || true)
echo "$out" | grep -q "entrap needs numpy" || { echo "python_package: no clear line without numpy: $out"; exit 1; }
echo "python_package: ok"
