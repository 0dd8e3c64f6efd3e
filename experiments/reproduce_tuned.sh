#!/usr/bin/env bash
# Both methods at their best (issue 15): AGENT and GRN tuned on
# paper-two-targets with the same optimiser (NSGA-II), the same budget, the
# same seeds (1 to 20) and the same objectives (time to entrap both targets
# at once, mean sector occupancy) under the same constraint (mean smallest
# inter-agent distance >= 2 m); then both compared, with their defaults and
# with the tuned parameters, on 100 held-out seeds (1001 to 1100):
#   runs/tuned/tune-agent/, runs/tuned/tune-grn/   the two tunings (docs/guides/tuning.md)
#   runs/tuned/compare-defaults/, runs/tuned/compare-tuned/   held-out comparisons
#   runs/tuned/report/   convergence and fronts (needs python3-matplotlib)
# Usage: experiments/reproduce_tuned.sh [BUDGET]   (default 2000 evaluations each)
set -euo pipefail
cd "$(dirname "$0")/.."
budget="${1:-2000}"
scripts/setup.sh
scripts/build.sh >/dev/null
out=runs/tuned
mkdir -p "$out"
common=(--minimize 'mean(first_step_all_targets_entrapped_at_once)' --maximize 'mean(mean_sector_occupancy)'
        --constraint 'mean(min_inter_agent_distance_m) >= 2' --seeds 20 --first-seed 1 --budget "$budget"
        --algorithm nsga2 --population 32 --seed 1 --holdout 100 --holdout-first-seed 1001)
# AGENT: its eleven gains, ranges, radii and decision weights (docs/reference/agent.md).
agent=(--param controller.agent.v_f=0.2:4 --param controller.agent.C_t=0.2:5:log --param controller.agent.a_t=0.1:2
       --param controller.agent.p_t=0.05:1 --param controller.agent.r_arep=5:40 --param controller.agent.p_arep=0.05:2:log
       --param controller.agent.r_trep=5:40 --param controller.agent.p_trep=0.05:2:log --param controller.agent.R_entrap=8:30
       --param controller.agent.decision.weights.count=0:60 --param controller.agent.decision.hysteresis=0:30)
# GRN: eleven of its pattern and dynamics parameters and its speed (docs/reference/grn.md), a_max 8 as in every comparison.
grn=(--set agents.a_max=8 --param controller.grn.speed=1:4 --param controller.grn.pattern.R_entrap=8:30
     --param controller.grn.pattern.group_distance=20:120 --param controller.grn.pattern.shape_h=-5:-0.2
     --param controller.grn.dynamics.a=1:20:log --param controller.grn.dynamics.m=1:20:log
     --param controller.grn.dynamics.c=10:200:log --param controller.grn.dynamics.k=10:150:log
     --param controller.grn.dynamics.z_gain=2:100:log --param controller.grn.dynamics.d_n=5:50
     --param controller.grn.dynamics.d_obs=2:25)
for c in agent grn; do
  if [ -f "$out/tune-$c/result.json" ]; then continue; fi
  if [ -f "$out/tune-$c/tune.json" ]; then
    build/entrap tune --resume "$out/tune-$c" --budget "$budget"
  else
    params=("${agent[@]}")
    [ "$c" = grn ] && params=("${grn[@]}")
    build/entrap tune paper-two-targets --controller "$c" --set preset=paper "${params[@]}" "${common[@]}" --out "$out/tune-$c"
  fi
done
held_out=(--first-seed 1001 --seeds 100 --set preset=paper --set grn:agents.a_max=8 --no-replay)
build/entrap compare paper-two-targets "${held_out[@]}" --out "$out/compare-defaults"
build/entrap compare paper-two-targets "${held_out[@]}" --overlay "$out/tune-agent/best.yaml" --overlay "$out/tune-grn/best.yaml" \
  --out "$out/compare-tuned"
if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  /usr/bin/python3 experiments/report.py "$out/tune-agent" "$out/tune-grn" --out "$out/report"
fi
