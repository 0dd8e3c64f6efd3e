#!/usr/bin/python3
"""The allocation table (issue 36): does every target get its share, for
preset paper, today's Seq decision, the defaults and GRN, on every scene
family.

Usage (after scripts/build.sh):
  PYTHONPATH=build/python /usr/bin/python3 experiments/allocation_table.py [SEEDS [FIRST_SEED [SCENE ...]]]

SEEDS seeds per scene and variant (default 100) from FIRST_SEED (default
1); SCENEs are the names below (default: all). Variants:
  paper     `preset: paper`, the published rule (Seq every step, radius counts)
  seq       the entrap defaults with the Seq decision alone (allocation seq,
            no damping: the defaults before issue 36)
  defaults  the entrap defaults (no key set)
  grn       GRN (agents.a_max 8, as in docs/results/experiments.md; not
            on the E-puck2 arena, which has no GRN setting, nor on the
            1000-agent crowd, where one run takes minutes)
More variants (AGENT with other keys) from the environment:
  ALLOCATION_VARIANTS='{"name": {"key.path": value, ...}, ...}'
and ONLY=name,name to run only those variants.
Per scene and variant, a markdown row: runs with every target entrapped at
once at some step, the median first step of it (seconds for the E-puck2
arena), the mean fraction of steps with every target entrapped [95 %
bootstrap interval], the mean sector occupancy [interval], the decision
switches per agent per 100 steps; for the crowds, how many (seed, target)
pairs have their committed count within the even share +- 4 at every
sample after settling (every 50 steps from step 750), and how many
samples do. Prints the time taken.
"""
import json
import os
import sys
import time

import numpy as np

import entrap

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
D = "controller.agent.decision."
# (name, scenario, even share for the crowds' share count or None)
SCENES = [
    ("paper-moving", "paper-two-targets", None),
    ("paper-still", os.path.join(ROOT, "scenarios", "allocation", "paper-still.yaml"), None),
    ("near-far", os.path.join(ROOT, "scenarios", "allocation", "serpentine-near-far.yaml"), None),
    ("three-distances", os.path.join(ROOT, "scenarios", "allocation", "serpentine-three.yaml"), None),
    ("maze-serpentine", "maze-serpentine", None),
    ("maze-rooms", "maze-rooms", None),
    ("rooms-10", os.path.join(ROOT, "scenarios", "narrow", "rooms-10.yaml"), None),
    ("door-8", os.path.join(ROOT, "scenarios", "narrow", "door-8.yaml"), None),
    ("crowd-200-10", os.path.join(ROOT, "bench", "crowd-200-10.yaml"), 20),
    ("crowd-1000-50", os.path.join(ROOT, "scenarios", "allocation", "crowd-1000-50.yaml"), 20),
    ("epuck-arena", "epuck-arena", None),
]
VARIANTS = {
    "paper": ("agent", {"preset": "paper"}),
    "seq": ("agent", {D + "allocation": "seq", D + "damping": 0}),
    "defaults": ("agent", {}),
    "grn": ("grn", {"agents.a_max": 8}),
}


def shares(scenario, controller, keys, seeds, first, share):
    """(pairs always within share +- 4, pairs, samples within, samples)."""
    pairs_in = pairs = samples_in = samples = 0
    for seed in range(first, first + seeds):
        r = entrap.run(scenario, seed=seed, trace=True, set={"controller.name": controller, **keys})
        c = r.trace["committed"]
        nt = len(r.scenario["targets"]["positions"]) if "positions" in r.scenario["targets"] else r.scenario["targets"]["count"]
        ok = np.ones(nt, dtype=bool)
        for k in range(750, c.shape[0], 50):
            counts = np.bincount(c[k][c[k] >= 0], minlength=nt)
            inside = (counts >= share - 4) & (counts <= share + 4)
            ok &= inside
            samples_in += int(inside.sum())
            samples += nt
        pairs_in += int(ok.sum())
        pairs += nt
    return pairs_in, pairs, samples_in, samples


# GRN is left out where one run takes minutes (crowd-1000-50: 239 s per run
# on this machine, 100 seeds about 3.3 hours on 2 cores).
SLOW_FOR_GRN = {"crowd-1000-50"}


def row(name, scenario, share, variant, seeds, first):
    controller, keys = VARIANTS[variant]
    if controller == "grn" and name in SLOW_FOR_GRN:
        return f"| {name} | {variant} | not run (239 s per run) | | | | | |"
    if controller == "grn" and name == "epuck-arena":
        # (GRN has no E-puck2 setting: its speed is above the robots' v_limit.)
        return f"| {name} | {variant} | not run (no E-puck2 setting of GRN) | | | | | |"
    c = entrap.compare(scenario, controllers=(controller,), seeds=seeds, first_seed=first, set=keys)
    a = {k: v[controller] for k, v in c["aggregate"].items()}
    at_once = a["first_step_all_targets_entrapped_at_once"]
    frac, occ = a["fraction_of_steps_all_targets_entrapped"], a["mean_sector_occupancy"]
    sw = a.get("decision_switches_per_agent_per_100_steps", {}).get("mean")
    median = at_once.get("median")
    when = "-" if median is None else (f"{median / 10:.1f} s" if name == "epuck-arena" else f"{median:g}")
    cells = [name, variant, f"{at_once['runs_with_value']}/{seeds}", when,
             f"{frac['mean']:.4f} [{frac['ci95'][0]:.4f}, {frac['ci95'][1]:.4f}]",
             f"{occ['mean']:.3f} [{occ['ci95'][0]:.3f}, {occ['ci95'][1]:.3f}]", "-" if sw is None else f"{sw:.2f}"]
    if share is not None and controller == "agent":
        p_in, p, s_in, s = shares(scenario, controller, keys, seeds, first, share)
        cells.append(f"{p_in}/{p} pairs, {s_in}/{s} samples")
    else:
        cells.append("-")
    return "| " + " | ".join(cells) + " |"


def main(argv):
    seeds = int(argv[1]) if len(argv) > 1 else 100
    first = int(argv[2]) if len(argv) > 2 else 1
    chosen = set(argv[3:])
    unknown = chosen - {s[0] for s in SCENES}
    if unknown:
        print(f"allocation_table.py: unknown scene(s) {sorted(unknown)}; known: {[s[0] for s in SCENES]}", file=sys.stderr)
        return 2
    for extra, keys in json.loads(os.environ.get("ALLOCATION_VARIANTS", "{}")).items():
        VARIANTS[extra] = ("agent", keys)
    only = [v for v in os.environ.get("ONLY", "").split(",") if v]
    for v in only:
        if v not in VARIANTS:
            print(f"allocation_table.py: unknown variant {v}; known: {list(VARIANTS)}", file=sys.stderr)
            return 2
    start = time.time()
    print("| scene | variant | all at once | median first step | fraction all entrapped | sector occupancy | switches /agent/100 steps | crowd shares within +-4 |")
    print("|---|---|---|---|---|---|---|---|")
    for name, scenario, share in SCENES:
        if chosen and name not in chosen:
            continue
        for variant in only or VARIANTS:
            print(row(name, scenario, share, variant, seeds, first), flush=True)
    print(f"\n{seeds} seeds from {first}; {time.time() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
