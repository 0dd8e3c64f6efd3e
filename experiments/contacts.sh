#!/usr/bin/env bash
# Integrator contacts (moves stopped at a wall or obstacle) summed over seeds
# 1..N on every built-in scenario, for the given --set overrides.
# Usage: experiments/contacts.sh N [key.path=value ...]   (after scripts/build.sh)
set -euo pipefail
n=$1; shift
sets=()
for s in "$@"; do sets+=(--set "$s"); done
line="${*:-defaults}:"
for sc in paper-two-targets scene1-obstacles scene2-passages open-arena; do
  total=0
  for seed in $(seq 1 "$n"); do
    out="${TMPDIR:-/tmp}/entrap-tool-run"
    build/entrap run "$sc" --seed "$seed" --no-trace --quiet --out "$out" "${sets[@]}"
    c=$(/usr/bin/python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["contacts"])' "$out/run.json")
    total=$((total + c))
  done
  line="$line $sc=$total"
done
echo "$line"
