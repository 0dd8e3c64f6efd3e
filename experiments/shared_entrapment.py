#!/usr/bin/python3
"""Who entraps: at the steps where every target of a run is entrapped, how
often by its own committed agents alone, and at which committed splits
(issue 36: why fixed shares cost entrapped time with moving targets).

Usage (after scripts/build.sh):
  PYTHONPATH=build/python /usr/bin/python3 experiments/shared_entrapment.py [SCENARIO [SEEDS]]

SCENARIO defaults to paper-two-targets (two targets), SEEDS to 40. For the
Seq decision alone (allocation seq) and the defaults, prints the steps
with both targets entrapped (all 6 sectors of 32 m occupied, computed
from the trace as docs/reference/indicators.md defines it), how many of
them by each target's own committed agents alone, and the most common
committed splits at those steps.
"""
import collections
import sys

import numpy as np

import entrap


def main(argv):
    scene = argv[1] if len(argv) > 1 else "paper-two-targets"
    seeds = int(argv[2]) if len(argv) > 2 else 40
    for name, keys in {"seq": {"controller.agent.decision.allocation": "seq"}, "defaults": {}}.items():
        splits, both, own_only = collections.Counter(), 0, 0
        for seed in range(1, seeds + 1):
            r = entrap.run(scene, seed=seed, trace=True, set=keys)
            c, P, T = r.trace["committed"], r.trace["positions"], r.trace["targets"]
            for k in range(c.shape[0]):
                every, own = True, True
                for j in range(T.shape[1]):
                    d = P[k] - T[k][j]
                    inside = (d ** 2).sum(1) < 32.0 ** 2
                    sector = ((np.arctan2(d[:, 1], d[:, 0]) % (2 * np.pi)) / (2 * np.pi) * 6).astype(int) % 6
                    every &= len(set(sector[inside])) == 6
                    own &= len(set(sector[inside & (c[k] == j)])) == 6
                if every:
                    both += 1
                    own_only += own
                    splits[tuple(np.bincount(c[k][c[k] >= 0], minlength=T.shape[1]))] += 1
        print(f"{name}: {both} steps with every target entrapped ({seeds} seeds), {own_only} by their own committed agents alone; "
              f"splits {splits.most_common(4)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
