#!/bin/bash
# The tuned linear rule beside the learned decision (issue 41): Eq. 10's
# weights a (distance) and b (count) tuned by CMA-ES on the same training
# family, objective, seeds and allocation (the Seq decision alone) as
# experiments/train_mlp.sh, held-out seeds 1001-1100 at the end.
#
#   experiments/train_linear.sh [BUDGET [SEEDS]]    (after scripts/build.sh)
#
# BUDGET evaluations (default 300), SEEDS per scene and evaluation (default
# 10). Writes runs/train-linear/ and scenarios/models/agent-linear-tuned.yaml
# (usable as --overlay), and prints the wall time. ENTRAP=PATH runs another
# build; OUT=DIR and MODEL=FILE write elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."
budget=${1:-300} seeds=${2:-10}
out=${OUT:-runs/train-linear} model=${MODEL:-scenarios/models/agent-linear-tuned.yaml}
mkdir -p "$(dirname "$out")" "$(dirname "$model")"
rm -rf "$out"
began=$(date +%s)
"${ENTRAP:-build/entrap}" tune paper-two-targets --controller agent --set controller.agent.decision.allocation=seq \
  --scene scenarios/allocation/paper-still.yaml --scene bench/crowd-200-10.yaml --across mean \
  --param controller.agent.decision.weights.distance=0.05:20:log --param controller.agent.decision.weights.count=0:200 \
  --maximize 'mean(fraction_of_steps_all_targets_entrapped)' \
  --start scenario --seeds "$seeds" --budget "$budget" --holdout 100 --out "$out"
end=$(date +%s)
{
  echo "# The tuned linear rule (issue 41): experiments/train_linear.sh $budget $seeds"
  echo "# ($((end - began)) s on this 2-core machine). Use: entrap run|compare SCENARIO --overlay $model"
  echo "controller:"
  echo "  agent:"
  echo "    decision:"
  echo "      allocation: seq"
  echo "      weights:"
  grep -E "^ +(distance|count):" "$out/best.yaml" | sed 's/^ */        /'
} > "$model"
echo "wrote $model"
echo "train_linear.sh: wall $((end - began)) s"
