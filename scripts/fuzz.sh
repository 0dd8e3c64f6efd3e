#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UndefinedBehaviorSanitizer)
# in build-fuzz/ and runs each for SECONDS (default 30) on its corpus in
# fuzz/corpus/NAME/. New inputs go to build-fuzz/corpus/NAME/ (the repository's
# corpus is read, never written); a crash, leak or hang fails the script and
# leaves the input in build-fuzz/artifacts/.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET ...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
shift || true
scripts/setup.sh
# clang and its libFuzzer and OpenMP runtimes (not needed by the normal build).
need=()
for p in clang libfuzzer-14-dev libomp-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DENTRAP_FUZZ=ON \
  -DENTRAP_CLI=OFF -DENTRAP_TESTS=OFF -DENTRAP_BENCH=OFF -DENTRAP_PYTHON=OFF -DENTRAP_INSTALL=OFF >/dev/null
cmake --build build-fuzz -j "$(nproc)"
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(fuzz_scenario fuzz_set fuzz_robots_file fuzz_pose fuzz_epuck_reply fuzz_run_folder)
mkdir -p build-fuzz/artifacts
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
for t in "${targets[@]}"; do
  name="${t#fuzz_}"
  mkdir -p "build-fuzz/corpus/$name"
  dict=()
  [ -f "fuzz/$name.dict" ] && dict=(-dict="fuzz/$name.dict")
  echo "fuzz: $t for ${seconds} s" >&2
  build-fuzz/fuzz/"$t" "build-fuzz/corpus/$name" "fuzz/corpus/$name" "${dict[@]}" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -max_len=8192 -artifact_prefix=build-fuzz/artifacts/"$name"- -print_final_stats=1 2>build-fuzz/"$name".log ||
    { tail -50 build-fuzz/"$name".log >&2; echo "fuzz: $t found a problem (see build-fuzz/artifacts/)" >&2; exit 1; }
  grep -E "stat::number_of_executed_units|stat::new_units_added" build-fuzz/"$name".log | tr '\n' ' ' >&2
  echo >&2
done
