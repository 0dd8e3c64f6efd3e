#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test.
# Usage: scripts/test.sh [--sanitize]   (--sanitize: under ASan + UBSan)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh "$@"
dir=build
if [ "${1:-}" = "--sanitize" ]; then
  dir=build-sanitize
  # Full stacks for leaks (the fast unwinder can stop short in libraries
  # built without frame pointers, and a fontconfig leak, suppressed by
  # tests/lsan.supp, then escapes its suppression now and then).
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0
  export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
fi
ctest --test-dir "$dir" --output-on-failure -j "$(nproc)"
# The Python package as Python users install it (pip into a venv, a wheel,
# cmake --install), not under the sanitizers (no Python module there).
if [ "${1:-}" != "--sanitize" ]; then tests/python_package.sh "$dir"; fi
