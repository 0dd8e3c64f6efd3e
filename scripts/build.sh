#!/usr/bin/env bash
# Configures and builds entrap. Usage: scripts/build.sh [--sanitize]
# Release build in build/, or an AddressSanitizer + UndefinedBehaviorSanitizer
# build in build-sanitize/.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=build
flags=(-DCMAKE_BUILD_TYPE=Release)
if [ "${1:-}" = "--sanitize" ]; then
  dir=build-sanitize
  # (No Python module: an instrumented module cannot load into an uninstrumented python3.
  # No MPI: OpenMPI's own allocations at exit would drown the leak checker.)
  flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DENTRAP_SANITIZE=ON -DENTRAP_BENCH=OFF -DENTRAP_PYTHON=OFF -DENTRAP_MPI=OFF)
fi
if [ "${CI:-}" = "true" ]; then flags+=(-DENTRAP_WERROR=ON); fi
cmake -S . -B "$dir" -G Ninja "${flags[@]}" >/dev/null
cmake --build "$dir" -j "$(nproc)"
