#!/bin/bash
# A/B timing of two builds on whole runs (the step and the indicators
# beside it) on this shared machine, whose two cores need not be equally
# fast.
#
#   scripts/ab_whole_run.sh OLD NEW [SCENE [STEPS [ROUNDS [KEY=VALUE ...]]]]
#
# OLD and NEW are copies of build/bench/entrap_indicator_time from the two
# builds (defaults: swarm_10k, 100 steps, 4 rounds; KEY=VALUE overrides the
# scene, e.g. targets.count=1000). Each round runs both at the same time,
# one on each core, one thread each, 3 repetitions; the cores are swapped
# every round, so a core's speed reaches both builds alike. Prints per
# round and as the geometric mean over the rounds the ratios new/old of
# the step plus the indicators, of the step, of the indicators, and of the
# ratio of the two inside each process (step over indicators: the measure
# when only the step changed, as the indicators then time the machine; its
# inverse when only the indicators changed). Below 1: the new build is
# faster. Needs two cores.
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 OLD_INDICATOR_TIME NEW_INDICATOR_TIME [SCENE [STEPS [ROUNDS [KEY=VALUE ...]]]]" >&2
  exit 2
fi
old=$1 new=$2 scene=${3:-swarm_10k} steps=${4:-100} rounds=${5:-4}
shift $(($# < 5 ? $# : 5))
for b in "$old" "$new"; do
  [ -x "$b" ] || { echo "$0: $b is not an executable" >&2; exit 2; }
done
[ "$(nproc)" -ge 2 ] || { echo "$0: needs two cores" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# Mean step and indicators (ns per agent-step) of one run's repetitions.
means() { awk 'NR > 2 { s += $2; i += $3; n++ } END { if (n == 0) exit 1; printf "%.3f %.3f", s / n, i / n }' "$1"; }
results=()
for ((r = 1; r <= rounds; ++r)); do
  if ((r % 2)); then co=0 cn=1; else co=1 cn=0; fi
  taskset -c "$co" "$old" "$scene" "$steps" 1 3 "$@" > "$out/old" &
  po=$!
  taskset -c "$cn" "$new" "$scene" "$steps" 1 3 "$@" > "$out/new" &
  pn=$!
  wait "$po" || { echo "$0: $old failed" >&2; exit 1; }
  wait "$pn" || { echo "$0: $new failed" >&2; exit 1; }
  results+=("$(means "$out/old") $(means "$out/new")")
  printf '\r%d/%d rounds' "$r" "$rounds" >&2
done
printf '\n' >&2
printf '%s\n' "${results[@]}" | awk '
  { so = $1; io = $2; sn = $3; in_ = $4
    t = (sn + in_) / (so + io); s = sn / so; i = in_ / io; q = (sn / in_) / (so / io)
    printf "round %d: old step %.1f ind %.1f, new step %.1f ind %.1f ns; new/old total %.4f step %.4f indicators %.4f step/indicators %.4f\n", NR, so, io, sn, in_, t, s, i, q
    lt += log(t); ls += log(s); li += log(i); lq += log(q); n++ }
  END { printf "geometric mean of %d rounds, new/old: total %.4f step %.4f indicators %.4f step/indicators %.4f\n", n, exp(lt / n), exp(ls / n), exp(li / n), exp(lq / n) }'
