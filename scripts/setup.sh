#!/usr/bin/env bash
# Installs the Debian packages entrap needs, only those that are missing.
# Safe to run again: it does nothing when everything is there.
set -euo pipefail

packages=(
  g++ cmake ninja-build pkg-config   # compiler and build
  libyaml-cpp-dev                    # scenario files
  libcli11-dev                       # the command line
  libpagmo-dev                       # entrap tune's optimisers (CMA-ES, NSGA-II, ...)
  libopenmpi-dev openmpi-bin         # compare, sweep and tune over MPI ranks (mpirun)
  nlohmann-json3-dev                 # run.json
  libcairo2-dev                      # snapshots (PNG)
  libgtest-dev                       # tests
  libbenchmark-dev                   # the benchmark program
  python3                            # experiments/ and scripts/
  python3-matplotlib                 # figures and report (experiments/report.py)
  pybind11-dev python3-dev           # the Python module (python/)
  python3-numpy                      # its arrays
  python3-pytest                     # its tests
  python3-venv python3-skbuild       # pip install . (scikit-build drives CMake; tests/python_package.sh)
  python3-build                      # python3 -m build --wheel (the same package as a wheel)
  python3-pandas                     # entrap.read_run and the other readers give DataFrames (numpy without it)
  python3-nbclient python3-ipykernel # the notebooks, run by the tests
  chromium                           # the replay page's browser test (headless)
  ffmpeg                             # animations (entrap render --video)
)

# The browser test's node package (no browser download: it uses /usr/bin/chromium).
install_node_packages() {
  local here
  here="$(cd "$(dirname "$0")/.." && pwd)/tests/browser"
  if [ ! -d "$here/node_modules/playwright-core" ] && command -v npm >/dev/null 2>&1; then
    echo "setup: installing playwright-core for the browser test" >&2
    (cd "$here" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
  fi
}

# node and npm run the browser test; this machine kind has them, else Debian's.
command -v node >/dev/null 2>&1 || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  install_node_packages
  exit 0
fi
echo "setup: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
install_node_packages
