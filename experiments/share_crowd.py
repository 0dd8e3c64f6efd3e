#!/usr/bin/python3
"""Shares in a crowd, the Seq decision against the share rule (issue 36).

Usage (after scripts/build.sh):
  PYTHONPATH=build/python /usr/bin/python3 experiments/share_crowd.py [AGENTS TARGETS [SEEDS]]

bench/crowd-200-10.yaml (200 agents, 10 Levy targets, 500 m arena) by
default; with AGENTS and TARGETS other than 200 and 10 the arena, the
agents' region and the targets' region grow with the square root of the
count (707 m for 400 agents). For allocation seq, the share rule with
needed agents held (share_hold 0), and the defaults (the share rule,
share_hold 2.5 agents), over SEEDS
seeds (default 3), prints: the committed agents per target every 50 steps
from step 750 on, how many of those samples lie within the even share +-
4 and their range; the fraction of steps with every target entrapped per
seed.
"""
import math
import os
import sys

import numpy as np

import entrap

SCENE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "bench", "crowd-200-10.yaml")


def main(argv):
    agents = int(argv[1]) if len(argv) > 1 else 200
    targets = int(argv[2]) if len(argv) > 2 else 10
    seeds = int(argv[3]) if len(argv) > 3 else 3
    sets = {}
    if (agents, targets) != (200, 10):
        g = math.sqrt(agents / 200)
        sets = {"agents.count": agents, "targets.count": targets, "arena.width": 500 * g, "arena.height": 500 * g,
                "agents.region": {"min": [20, 20], "max": [200 * g, 200 * g]},
                "targets.region": {"min": [100 * g, 100 * g], "max": [400 * g, 400 * g]}}
    share = agents // targets
    variants = {"seq": {"controller.agent.decision.allocation": "seq"},
                "share, held": {"controller.agent.decision.share_hold": 0},
                "defaults (share, hold 2.5)": {}}
    for alloc, keys in variants.items():
        inside = total = 0
        lo, hi = math.inf, 0
        fractions = []
        for seed in range(1, seeds + 1):
            r = entrap.run(SCENE, seed=seed, trace=True, set={**sets, **keys})
            c = r.trace["committed"]
            for k in range(750, c.shape[0], 50):
                counts = np.bincount(c[k][c[k] >= 0], minlength=targets)
                lo, hi = min(lo, counts.min()), max(hi, counts.max())
                inside += int(((counts >= share - 4) & (counts <= share + 4)).sum())
                total += targets
            fractions.append(round(r.metrics["fraction_of_steps_all_targets_entrapped"], 3))
        print(f"{alloc}: {agents} agents, {targets} targets, seeds 1-{seeds}: committed per target after step 750 within "
              f"{share} +- 4 in {inside} of {total} samples (range {lo} to {hi}); fraction of steps all entrapped {fractions}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
