#!/usr/bin/env bash
# Integrator contacts (moves held back by the safety net) summed over seeds
# 1..N on every built-in scenario, for the given --set overrides.
# Usage: tools/contacts.sh N [key.path=value ...]   (after scripts/build.sh)
set -euo pipefail
n=$1; shift
sets=()
for s in "$@"; do sets+=(--set "$s"); done
line="${*:-defaults}:"
for sc in paper-two-targets scene1-obstacles scene2-passages open-arena; do
  total=0
  for seed in $(seq 1 "$n"); do
    c=$(build/entrap run "$sc" --seed "$seed" --no-trace --out "${TMPDIR:-/tmp}/entrap-tool-run" "${sets[@]}" | awk '/held back by the integrator/ {print $NF}')
    total=$((total + c))
  done
  line="$line $sc=$total"
done
echo "$line"
