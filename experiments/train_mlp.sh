#!/bin/bash
# Trains the learned Seq decision (issue 41): a network of the five factors
# (distance, count, deficit, priority, own), one hidden layer of HIDDEN relu
# neurons, its weights tuned by CMA-ES across a training family (the open
# scene with moving and with still targets, the 200-agent crowd), with the
# Seq decision alone (allocation seq: the network must learn the
# allocation), maximising the mean fraction of steps with every target
# entrapped; held-out seeds 1001-1100 at the end.
#
#   experiments/train_mlp.sh [BUDGET [HIDDEN [SEEDS]]]    (after scripts/build.sh)
#
# BUDGET evaluations (default 600), HIDDEN neurons (default 8), SEEDS per
# scene and evaluation (default 10). Writes runs/train-mlp/ (the tune
# folder) and scenarios/models/agent-mlp.yaml (the network, usable as
# --overlay), and prints the wall time. ENTRAP=PATH runs another build.
set -euo pipefail
cd "$(dirname "$0")/.."
budget=${1:-600} hidden=${2:-8} seeds=${3:-10}
out=runs/train-mlp
mkdir -p runs scenarios/models
n=$(( 5 * hidden + hidden + hidden + 1 ))
shape=$(mktemp --suffix=.yaml)
trap 'rm -f "$shape"' EXIT
zeros=$(python3 -c "print(', '.join(['0'] * $n))")
cat > "$shape" <<YAML
controller:
  agent:
    decision:
      allocation: seq
      model: mlp
      mlp:
        factors: [distance, count, deficit, priority, own]
        hidden: [$hidden]
        activation: relu
        weights: [$zeros]
YAML
rm -rf "$out"
start=$(date +%s)
"${ENTRAP:-build/entrap}" tune paper-two-targets --controller agent --overlay "$shape" \
  --scene scenarios/allocation/paper-still.yaml --scene bench/crowd-200-10.yaml --across mean \
  --param-vector controller.agent.decision.mlp.weights=-2:2 \
  --maximize 'mean(fraction_of_steps_all_targets_entrapped)' \
  --seeds "$seeds" --budget "$budget" --holdout 100 --out "$out"
end=$(date +%s)
# The model: the shape with the best weights, one overlay.
/usr/bin/python3 - "$shape" "$out/best.yaml" scenarios/models/agent-mlp.yaml "$budget" "$hidden" "$seeds" $((end - start)) <<'PY'
import json, re, sys
shape, best, dest, budget, hidden, seeds, secs = sys.argv[1:]
# (best.yaml writes the list on one line: "weights: [w0, w1, ...]".)
weights = json.loads(re.search(r"weights: (\[.*\])", open(best).read()).group(1))
text = re.sub(r"weights: \[.*\]", "weights: " + json.dumps(weights), open(shape).read())
with open(dest, "w") as f:
    f.write(f"# The learned Seq decision (issue 41): experiments/train_mlp.sh {budget} {hidden} {seeds}\n"
            f"# ({secs} s on this 2-core machine). Use: entrap run|compare SCENARIO --overlay {dest}\n" + text)
print(f"wrote {dest} ({len(weights)} weights)")
PY
echo "train_mlp.sh: wall $((end - start)) s"
