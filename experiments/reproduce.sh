#!/usr/bin/env bash
# Reproduces the paper's AGENT-versus-GRN experiments (section 4.2) on the
# built-in paper-two-targets scene: 12 agents, 2 Levy targets at 1.8 m/step,
# GRN at a constant 3.6 m/step (with a_max 8 so it can turn in one step),
# 100 seeds per controller, targets identical per seed:
#   runs/paper-compare-1000/  1000-step runs (the paper's Figs. 5 to 10)
#   runs/paper-compare-240/   240-step runs (the grouping statistics, Fig. 4)
#   runs/paper-agent-seed1/, runs/paper-grn-seed1/   one run each, for the time series
#   runs/paper-compare-1000/report/   figures like Figs. 4 to 10 and report.md
#                                     (needs Debian's python3-matplotlib)
#   runs/epuck-arena-compare/   the real-world setting (section 5, Table 1):
#                               AGENT on 10 simulated E-puck2 robots, times in seconds
# Every run under `preset: paper`, the published form (its bytes are those
# of the runs before the defaults changed, issue 35).
# Extra arguments go to every `entrap compare` call (e.g. --seeds 20).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh >/dev/null
build/entrap compare paper-two-targets --seeds 100 --set preset=paper --set grn:agents.a_max=8 --out runs/paper-compare-1000 "$@"
build/entrap compare paper-two-targets --seeds 100 --steps 240 --set grn:agents.a_max=8 --out runs/paper-compare-240 "$@"
build/entrap compare epuck-arena --controllers agent --seeds 100 --set preset=paper --no-replay --out runs/epuck-arena-compare "$@"
build/entrap run paper-two-targets --seed 1 -q --set preset=paper --out runs/paper-agent-seed1
build/entrap run paper-two-targets --seed 1 -q --set preset=paper --set controller.name=grn --set agents.a_max=8 --out runs/paper-grn-seed1
if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  /usr/bin/python3 experiments/report.py runs/paper-compare-1000 runs/paper-agent-seed1 runs/paper-grn-seed1
else
  echo "reproduce: python3-matplotlib is not installed; the numbers are written, the figures are not" >&2
fi
