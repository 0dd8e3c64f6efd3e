#!/usr/bin/env bash
# Where a lone agent stops in front of a wall with its target behind it
# (experiments/wall-ahead.yaml, direct navigation, 300 steps), for preset
# paper and the defaults and three r_wall: the stop radius of
# docs/reference/agent.md, "Walls and obstacles".
# Usage: experiments/stop_radius.sh   (after scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${TMPDIR:-/tmp}/entrap-stop-radius"
for preset in paper entrap; do
  for r_wall in 8 4 1; do
    build/entrap run experiments/wall-ahead.yaml --set preset=$preset --set controller.agent.wall.r_wall=$r_wall -q --out "$out" --force
    /usr/bin/python3 - "$out/trace.csv" "$preset" "$r_wall" <<'PY'
import csv, sys
last = [r for r in csv.DictReader(open(sys.argv[1])) if r["kind"] == "agent"][-1]
print(f"preset {sys.argv[2]}, r_wall {sys.argv[3]}: the centre ends {98 - float(last['x']):.3f} m before the wall, "
      f"moving at {float(last['vx']):+.4f} m/step")
PY
  done
done
