#!/bin/bash
# Trains the learned Seq decision (issue 41): a network of four factors
# (distance, count, deficit, own; FACTORS='distance, count, ...' for
# others), one hidden layer of HIDDEN relu
# neurons, its weights tuned by CMA-ES across a training family (the open
# scene with moving and with still targets, the 200-agent crowd), with the
# Seq decision alone (allocation seq: the network must learn the
# allocation), maximising the mean fraction of steps with every target
# entrapped; held-out seeds 1001-1100 at the end. CMA-ES starts at a
# network that decides as the linear rule does (neuron 0 is
# relu(0.2 distance + count + 1), the score that neuron less 1: (r + 20 N)
# / 160, Eq. 10 with its defaults; every other weight 0), with a first step
# of SIGMA of each weight's range -2..2: a search near the paper's rule.
#
#   experiments/train_mlp.sh [BUDGET [HIDDEN [SEEDS [SIGMA]]]]    (after scripts/build.sh)
#
# Not the priority: the training family's targets are all equal, so its
# weights would be untrained and a scene with priorities would meet
# whatever they drifted to (measured: docs/results/experiments.md, "A
# learned decision"); like Eq. 10's default (w_priority 0) the network
# ignores them. Train with it on a family that varies priorities.
#
# BUDGET evaluations (default 3000), HIDDEN neurons (default 8), SEEDS per
# scene and evaluation (default 10), SIGMA (default 0.05). Writes
# runs/train-mlp/ (the tune folder) and scenarios/models/agent-mlp.yaml
# (the network, usable as --overlay), and prints the wall time.
# ENTRAP=PATH runs another build; OUT=DIR and MODEL=FILE write elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."
budget=${1:-3000} hidden=${2:-8} seeds=${3:-10} sigma=${4:-0.05}
factors=${FACTORS:-distance, count, deficit, own}
case "$factors" in distance,\ count*) ;; *) echo "train_mlp.sh: FACTORS must begin with 'distance, count' (the start is the linear rule)" >&2; exit 2 ;; esac
out=${OUT:-runs/train-mlp} model=${MODEL:-scenarios/models/agent-mlp.yaml}
mkdir -p "$(dirname "$out")" "$(dirname "$model")"
shape=$(mktemp --suffix=.yaml)
trap 'rm -f "$shape"' EXIT
# (Layer after layer: the hidden rows (one weight per factor), their
# biases, the output row, its bias; distance and count first.)
start=$(/usr/bin/python3 -c "
h, f = $hidden, len('$factors'.split(','))
w = [0.0] * (f * h + h + h + 1)
w[0], w[1] = 0.2, 1.0           # neuron 0: 0.2 distance + count
w[f * h] = 1.0                  # its bias
w[f * h + h] = 1.0              # the output: neuron 0
w[-1] = -1.0                    # less 1
print(', '.join(repr(x) for x in w))")
cat > "$shape" <<YAML
controller:
  agent:
    decision:
      allocation: seq
      model: mlp
      mlp:
        factors: [$factors]
        hidden: [$hidden]
        activation: relu
        weights: [$start]
YAML
rm -rf "$out"
began=$(date +%s)
"${ENTRAP:-build/entrap}" tune paper-two-targets --controller agent --overlay "$shape" \
  --scene scenarios/allocation/paper-still.yaml --scene bench/crowd-200-10.yaml --across mean \
  --param-vector controller.agent.decision.mlp.weights=-2:2 \
  --maximize 'mean(fraction_of_steps_all_targets_entrapped)' \
  --start scenario --sigma "$sigma" --seeds "$seeds" --budget "$budget" --holdout 100 --out "$out"
end=$(date +%s)
# The model: the shape with the best weights, one overlay.
/usr/bin/python3 - "$shape" "$out/best.yaml" "$model" "$budget" "$hidden" "$seeds" "$sigma" $((end - began)) <<'PY'
import json, re, sys
shape, best, dest, budget, hidden, seeds, sigma, secs = sys.argv[1:]
# (best.yaml writes the list on one line: "weights: [w0, w1, ...]".)
weights = json.loads(re.search(r"weights: (\[.*\])", open(best).read()).group(1))
text = re.sub(r"weights: \[.*\]", "weights: " + json.dumps(weights), open(shape).read())
with open(dest, "w") as f:
    f.write(f"# The learned Seq decision (issue 41): experiments/train_mlp.sh {budget} {hidden} {seeds} {sigma}\n"
            f"# ({secs} s on this 2-core machine). Use: entrap run|compare SCENARIO --overlay {dest}\n" + text)
print(f"wrote {dest} ({len(weights)} weights)")
PY
echo "train_mlp.sh: wall $((end - began)) s"
