#!/usr/bin/env bash
# Geodesic navigation (issue 16): AGENT direct, AGENT geodesic and GRN on the
# maze scenes (Levy and stationary targets) and on the paper's scenes, 100
# seeds each (entrap sweep over controller.agent.navigation; GRN with
# agents.a_max=8 as in every comparison), then a table per folder:
#   runs/navigation/<scene>-<motion>/   runs.csv, aggregate.csv, tests.csv, report/
#   runs/navigation/summary.md           the table of docs/results/experiments.md
# Usage: experiments/reproduce_navigation.sh [SEEDS]   (default 100)
set -euo pipefail
cd "$(dirname "$0")/.."
seeds="${1:-100}"
scripts/setup.sh
scripts/build.sh >/dev/null
out=runs/navigation
mkdir -p "$out"
for scene in maze-serpentine maze-rooms maze-u-trap paper-two-targets scene1-obstacles scene2-passages; do
  for motion in levy stationary; do
    dir="$out/$scene-$motion"
    rm -rf "$dir"
    /usr/bin/time -f "$scene $motion: wall %e s" build/entrap sweep "$scene" --vary controller.agent.navigation=direct,geodesic \
      --set preset=paper --set targets.motion=$motion --controllers agent,grn --set grn:agents.a_max=8 --seeds "$seeds" --out "$dir" >/dev/null
  done
done
/usr/bin/python3 experiments/navigation_table.py "$out" > "$out/summary.md"
cat "$out/summary.md"
