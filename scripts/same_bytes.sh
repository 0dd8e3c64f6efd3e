#!/bin/bash
# Checks that two builds of entrap write the same bytes: runs a list of
# scenes (the paper's, open arenas with many targets in every Seq mode,
# GRN, local sensing, failures, obstacles, mazes, the E-puck2 arena, two
# threads, geodesic navigation with 60 targets) with each and compares metrics.json, metrics.csv and trace.csv.
#
#   scripts/same_bytes.sh OLD_ENTRAP NEW_ENTRAP [WORK_DIR]
#
# OLD_ENTRAP and NEW_ENTRAP are the two builds' `entrap` programs (e.g. a
# reference built in a git worktree). Prints each file that differs, and
# "all same" (exit 0) when none does. Takes under a minute per build.
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 OLD_ENTRAP NEW_ENTRAP [WORK_DIR]" >&2
  exit 2
fi
old=$1 new=$2 work=${3:-$(mktemp -d)}
for b in "$old" "$new"; do
  [ -x "$b" ] || { echo "$0: $b is not an executable" >&2; exit 2; }
done
wide="--set arena.width=1200 --set arena.height=1200 --set agents.region.max=[1000,1000] --set targets.region.max=[1150,1150]"
cases=(
  "paper|paper-two-targets|--steps 400"
  "t60|open-arena|--steps 300 --set agents.count=300 --set targets.count=60 $wide"
  "t400|open-arena|--steps 200 --set agents.count=2000 --set targets.count=400 $wide"
  "t400th|open-arena|--steps 200 --threads 2 --set agents.count=2000 --set targets.count=400 $wide"
  "t2000|open-arena|--steps 100 --set agents.count=3000 --set targets.count=2000 $wide"
  "tcommit|open-arena|--steps 200 --set agents.count=1000 --set targets.count=300 --set controller.agent.decision.count_mode=committed $wide"
  "tnodist|open-arena|--steps 150 --set agents.count=1000 --set targets.count=300 --set controller.agent.decision.weights.distance=0 $wide"
  "tprio|open-arena|--steps 150 --set agents.count=1000 --set targets.count=300 --set controller.agent.decision.weights.priority=3 --set controller.agent.decision.hysteresis=5 $wide"
  "tgrn|open-arena|--steps 30 --set agents.count=100 --set targets.count=50 --set controller.name=grn $wide"
  "tlocal|open-arena|--steps 150 --set agents.count=1000 --set targets.count=300 --set sensing.target_range=60 --set sensing.comm_range=60 $wide"
  "tfail|open-arena|--steps 150 --set agents.count=1000 --set targets.count=300 --set agents.failures.mode=stop --set agents.failures.probability=0.002 $wide"
  "tobst|scene1-obstacles|--steps 300 --set agents.count=30"
  "tgeo|scene1-obstacles|--steps 200 --set agents.count=30 --set targets.count=60 --set controller.agent.navigation=geodesic"
  "maze|maze-serpentine|--steps 300"
  "mazet|maze-rooms|--steps 200"
  "epuck|epuck-arena|--steps 300"
)
bad=0
for c in "${cases[@]}"; do
  IFS='|' read -r name scene args <<< "$c"
  for side in old new; do
    bin=$old
    [ "$side" = new ] && bin=$new
    rm -rf "$work/$side/$name"
    mkdir -p "$work/$side"
    # shellcheck disable=SC2086
    "$bin" run "$scene" $args --out "$work/$side/$name" --no-render -q || { echo "$name: $side build failed"; bad=1; }
  done
  for f in metrics.json metrics.csv trace.csv; do
    cmp -s "$work/old/$name/$f" "$work/new/$name/$f" || { echo "DIFF $name/$f"; bad=1; }
  done
done
[ $bad = 0 ] && echo "all same"
exit $bad
