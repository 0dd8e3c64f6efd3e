#!/usr/bin/env bash
# Installs a configured and built entrap (BUILD_DIR) into a temporary
# prefix, then builds examples/embed against it twice, as a user would: a
# separate CMake project with find_package(entrap), and one g++ command with
# pkg-config; both programs are run.
# Usage: tests/install.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/entrap-install.XXXXXX")
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
test -f "$work/prefix/lib/cmake/entrap/entrapConfig.cmake"
test -f "$work/prefix/include/entrap/entrap.hpp"
test ! -e "$work/prefix/include/entrap/lanes.hpp"   # private headers stay private
# Static or shared, as the build was made.
shared=$(grep -Eq '^BUILD_SHARED_LIBS:[A-Z]+=(ON|1|TRUE|YES)$' "$build/CMakeCache.txt" && echo 1 || echo 0)
if [ "$shared" = 1 ]; then
  # Hidden symbols: the public interface is exported, the private front end is not.
  lib="$work/prefix/lib/libentrap_core.so"
  nm -DC "$lib" > "$work/symbols"
  grep -q ' T entrap::parse_scenario(' "$work/symbols"
  if grep -Eq ' T entrap::(yaml_reader|parse_yaml)\(' "$work/symbols"; then
    echo "install.sh: private symbols are exported from $lib" >&2
    exit 1
  fi
fi

# A sanitizer build's libraries need the sanitizers in the program too.
san=()
if grep -Eq '^ENTRAP_SANITIZE:[A-Z]+=(ON|1|TRUE|YES)$' "$build/CMakeCache.txt"; then san=(-fsanitize=address,undefined); fi

# 1. find_package(entrap) in a project of its own.
cmake -S "$src/examples/embed" -B "$work/cmake-build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_CXX_FLAGS="${san[*]:-}" -DCMAKE_EXE_LINKER_FLAGS="${san[*]:-}" >/dev/null
cmake --build "$work/cmake-build" >/dev/null
LD_LIBRARY_PATH="$work/prefix/lib" "$work/cmake-build/embed" > "$work/cmake.out"
grep -q "entrap .*: ok" "$work/cmake.out"

# 2. pkg-config and one compiler command.
export PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig"
static=""
[ "$shared" = 1 ] || static="--static"
# shellcheck disable=SC2046
g++ -O2 "${san[@]}" -o "$work/embed-pc" "$src/examples/embed/main.cpp" $(pkg-config --cflags --libs $static entrap)
LD_LIBRARY_PATH="$work/prefix/lib" "$work/embed-pc" > "$work/pc.out"
grep -q "entrap .*: ok" "$work/pc.out"
# Both builds ran the same simulation: the same lines.
diff "$work/cmake.out" "$work/pc.out"
echo "install.sh: ok ($([ "$shared" = 1 ] && echo shared || echo static) libraries)"
