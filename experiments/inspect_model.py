#!/usr/bin/python3
"""What a learned Seq decision learned (issue 41), read with entrap.load_model.

Usage (after scripts/build.sh):
  PYTHONPATH=build/python /usr/bin/python3 experiments/inspect_model.py [MODEL]

MODEL defaults to scenarios/models/agent-mlp.yaml. Prints the network's
shape; how many metres of distance one more agent at a target weighs (the
linear rule: b / a, 20 m with the defaults) at several distances, for a
target the agent is not committed to, with 3 agents there and the even
share of 6; what being the agent's own target is worth, in metres; the
score against distance and count; and the share of a grid of inputs on
which each hidden neuron is active (0: a dead neuron).
"""
import os
import sys

import numpy as np

import entrap

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "scenarios", "models", "agent-mlp.yaml")
    m = entrap.load_model(path)
    print(m)

    def score(**k):
        return m.score(m.inputs(**k))

    print("\none more agent at a target (count + 1, deficit - 1; 3 agents there, need 6), in metres of distance:")
    for d in (10, 20, 40, 80, 160, 320):
        per_m = score(distance=d + 1, count=3, deficit=3) - score(distance=d, count=3, deficit=3)
        per_agent = score(distance=d, count=4, deficit=2) - score(distance=d, count=3, deficit=3)
        print("  at %3d m: %6.1f m" % (d, per_agent / per_m) if per_m > 0 else "  at %3d m: (score not rising with distance)" % d)
    print("\nthe own target's bonus (score without own less with own; 6 agents, need 6), in metres:")
    for d in (10, 40, 160):
        per_m = score(distance=d + 1, count=6, deficit=0) - score(distance=d, count=6, deficit=0)
        bonus = score(distance=d, count=6, deficit=0) - score(distance=d, count=6, deficit=1, own=1)
        print("  at %3d m: %6.1f m" % (d, bonus / per_m) if per_m > 0 else "  at %3d m: -" % d)
    print("\nscore (lower is chosen) against distance (columns, m) and agents there (rows), need 6, not own:")
    distances = (5, 20, 40, 80, 160, 320)
    print("  count " + "".join("%8d" % d for d in distances))
    for c in (0, 3, 6, 10, 20):
        print("  %5d " % c + "".join("%8.2f" % score(distance=d, count=c, deficit=6 - c) for d in distances))
    if m.hidden:
        w, b = m.layers[0]
        grid = np.array([m.inputs(distance=d, count=c, deficit=f, own=o) for d in np.linspace(0, 400, 41) for c in range(0, 25, 2)
                         for f in range(-10, 11, 2) for o in (0, 1)])
        active = ((grid @ w.T + b) > 0).mean(axis=0)
        print("\nfirst hidden layer, share of the grid (distance 0-400 m, count 0-24, deficit -10-10, own 0/1) where each neuron is active:")
        print("  " + " ".join("%.2f" % a for a in active))


if __name__ == "__main__":
    main()
