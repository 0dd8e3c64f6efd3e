"""Decision models: load and inspect a learned Seq decision (issue 41).

A model file is an overlay (scenarios/models/agent-mlp.yaml, written by
experiments/train_mlp.sh) that sets ``controller.agent.decision.model: mlp``
and its network::

    import entrap
    m = entrap.load_model("scenarios/models/agent-mlp.yaml")
    m.factors            # ['distance', 'count', 'deficit', 'own']
    m.layers[0][0].shape # (8, 4): the first layer's weights (outputs x inputs)
    m.score(m.inputs(distance=40.0, count=3, deficit=1))   # one target's score

The file is read by entrap itself (the same checks as ``entrap run
--overlay``: a bad file raises entrap.ScenarioError naming file, line and
key), so Python sees exactly the network the simulator runs.
"""

import os

import numpy as np

from . import _entrap


class SeqModel:
    """The learned Seq decision of a model file: its factors (inputs, in
    order), hidden widths, activation ('relu' or 'tanh'), flat `weights`
    (numpy, as in the file), `layers` ([(W, b)], W outputs x inputs) and
    `count_radius` (m, the distance factor's scale). The agent commits to the
    target of the lowest score."""

    def __init__(self, path, decision):
        mlp = decision["mlp"]
        self.path = os.fspath(path)
        self.factors = list(mlp["factors"])
        self.hidden = [int(h) for h in mlp.get("hidden", [])]
        self.activation = mlp.get("activation", "relu")
        self.allocation = decision.get("allocation")
        self.count_radius = float(decision["count_radius"])
        self.weights = np.asarray(mlp["weights"], dtype=float)
        self.layers = []
        at, width = 0, len(self.factors)
        for out in self.hidden + [1]:
            w = self.weights[at:at + width * out].reshape(out, width)
            b = self.weights[at + width * out:at + width * out + out]
            self.layers.append((w, b))
            at, width = at + width * out + out, out

    def inputs(self, distance=0.0, count=0.0, deficit=0.0, priority=0.0, own=0.0):
        """One target's network inputs, normalised as the simulator does:
        distance (m) / count_radius, count and deficit (agents) / 8, minus
        the priority, own 1 for the agent's own target; in factor order."""
        raw = {"distance": distance / self.count_radius, "count": count / 8.0, "deficit": deficit / 8.0,
               "priority": -priority, "own": own}
        return np.array([raw[f] for f in self.factors], dtype=float)

    def score(self, x):
        """The score of inputs x (one target, or rows of targets), as the
        simulator computes it up to the order of its sums' roundings."""
        a = np.atleast_2d(np.asarray(x, dtype=float))
        for i, (w, b) in enumerate(self.layers):
            a = a @ w.T + b
            if i + 1 < len(self.layers):
                a = np.maximum(a, 0.0) if self.activation == "relu" else np.tanh(a)
        s = a[:, 0]
        return float(s[0]) if np.ndim(x) == 1 else s

    def __repr__(self):
        shape = " -> ".join(str(n) for n in [len(self.factors)] + self.hidden + [1])
        return "SeqModel(%s: %s, %s, %d weights)" % (self.path, shape, self.activation, self.weights.size)


def load_model(path, scenario="paper-two-targets"):
    """The SeqModel of a model file (an overlay with decision.model: mlp),
    read by entrap over `scenario` (for the defaults it leaves, such as
    count_radius). Raises entrap.ScenarioError for a bad file, ValueError for
    one that sets no network."""
    resolved = _entrap._resolved(scenario, [os.fspath(path)])
    decision = resolved.get("controller", {}).get("agent", {}).get("decision", {})
    if decision.get("model") != "mlp" or "mlp" not in decision:
        raise ValueError("%s: sets no learned decision (controller.agent.decision.model: mlp with decision.mlp)" % os.fspath(path))
    return SeqModel(path, decision)
