#!/usr/bin/env bash
# The ways a program uses entrap, each built and run (CI runs this after the
# tests; tests/install.sh, the static install, is also one of the tests):
#   1. shared libraries (BUILD_SHARED_LIBS=ON), installed, used through
#      find_package(entrap) and through pkg-config;
#   2. entrap as a subproject (add_subdirectory).
# Usage: tests/consumers.sh   (from anywhere; builds under build-consumers/)
set -euo pipefail
cd "$(dirname "$0")/.."
out=build-consumers
werror=()
if [ "${CI:-}" = "true" ]; then werror=(-DENTRAP_WERROR=ON); fi
cmake -S . -B "$out/shared" -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=ON \
  -DENTRAP_TESTS=OFF -DENTRAP_BENCH=OFF -DENTRAP_CLI=OFF -DENTRAP_PYTHON=OFF "${werror[@]}" >/dev/null
cmake --build "$out/shared" -j "$(nproc)" >/dev/null
tests/install.sh "$out/shared"
cmake -S examples/subdirectory -B "$out/subdirectory" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$out/subdirectory" -j "$(nproc)" >/dev/null
"$out/subdirectory/embed" | grep "entrap .*: ok"
echo "consumers.sh: ok"
