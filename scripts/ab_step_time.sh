#!/bin/bash
# A/B timing of two builds of the step on this (shared, noisy) machine.
#
#   scripts/ab_step_time.sh OLD_STEP_TIME NEW_STEP_TIME [SCENE [ROUNDS [THREADS [NEW_SCENE]]]]
#
# OLD_STEP_TIME and NEW_STEP_TIME are copies of build/bench/entrap_step_time
# from the two builds. They run alternately on the same core (both cores
# for THREADS > 1), ROUNDS times each (default 16), 30 samples a run; the
# fastest sample of each run is kept and the ratio new/old of each adjacent
# pair is taken. Prints both fastest times and the median and quartiles of
# the ratios: below 1 means the new build is faster. Adjacent runs see the
# same machine state, so the ratios spread far less than the times.
# NEW_SCENE: the new build runs that scene instead (one build, two scenes:
# the learned decision's cost, `... build/bench/entrap_step_time
# build/bench/entrap_step_time crowd_linear 16 1 crowd_mlp`).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 OLD_STEP_TIME NEW_STEP_TIME [SCENE [ROUNDS [THREADS [NEW_SCENE]]]]" >&2
  exit 2
fi
old=$1 new=$2 scene=${3:-swarm_10k} rounds=${4:-16} threads=${5:-1}
new_scene=${6:-$scene}
for b in "$old" "$new"; do
  [ -x "$b" ] || { echo "$0: $b is not an executable" >&2; exit 2; }
done
cpus=0
[ "$threads" -gt 1 ] && cpus=0-$((threads - 1))
fastest() { taskset -c "$cpus" "$1" "$2" 30 "$threads" | cut -d' ' -f1; }
ratios=() olds=() news=()
for ((r = 1; r <= rounds; ++r)); do
  # Alternate which build goes first.
  if ((r % 2)); then a=$(fastest "$old" "$scene"); b=$(fastest "$new" "$new_scene"); else b=$(fastest "$new" "$new_scene"); a=$(fastest "$old" "$scene"); fi
  olds+=("$a") news+=("$b")
  ratios+=("$(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.4f", b / a }')")
  printf '\r%d/%d rounds' "$r" "$rounds" >&2
done
printf '\n' >&2
min() { printf '%s\n' "$@" | sort -g | head -1; }
sorted=$(printf '%s\n' "${ratios[@]}" | sort -g)
pick() { printf '%s\n' "$sorted" | sed -n "$1p"; }
n=${#ratios[@]}
echo "old fastest $(min "${olds[@]}") ns, new fastest $(min "${news[@]}") ns per agent-step;" \
  "new/old median $(pick $(((n + 1) / 2))) (quartiles $(pick $(((n + 3) / 4))) $(pick $(((3 * n + 3) / 4))))"
