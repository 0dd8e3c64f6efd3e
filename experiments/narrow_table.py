#!/usr/bin/python3
"""The narrow-scene table (issue 35): passage, time to pass and entrapment
against the width of the passage, for preset paper, the defaults and GRN.

Usage (after scripts/build.sh and experiments/narrow_scenes.py):
  PYTHONPATH=build/python /usr/bin/python3 experiments/narrow_table.py [SEEDS [SCENE ...]]

SEEDS seeds per scene and controller (default 100); SCENEs are names in
scenarios/narrow/ (default: all of them). Rows per scene and controller:
- doors and corridors: the mean fraction of agents past the passage at the
  end, the runs in which every agent got through, the median step at which
  the last one did (over those runs), the runs that entrapped the target
  (all sectors occupied at once at some step), and the smallest gap between
  a body's surface and a wall or obstacle in any run (metres, from
  experiments/crossings.py's geometry);
- mazes and the cup: the runs that entrapped every target at least once and
  all at once, the median first step of all at once, the smallest gap.
Controllers: paper (`preset: paper`, the published form: direct navigation
unless the scene sets it), agent (the defaults), grn (agents.a_max 8, as in
docs/results/experiments.md). Prints a markdown table and the time taken.
"""
import glob
import os
import sys
import time

import numpy as np

import entrap

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import crossings  # noqa: E402

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenarios", "narrow")
# Where a passage ends (x, metres): past it an agent is through.
EXIT = {"door": 102.0, "corridor": 140.0}
SETS = {"paper": {"preset": "paper"}, "agent": {}, "grn": {"controller.name": "grn", "agents.a_max": 8}}


def smallest_gap(scenario, positions):
    obstacles = scenario.get("obstacles", [])
    w, h = scenario["arena"]["width"], scenario["arena"]["height"]
    # (Every 5th step and the last: enough to see a body at a wall, far cheaper.)
    pts = np.concatenate([positions[::5].reshape(-1, 2), positions[-1]])
    return min(crossings.clearance(obstacles, w, h, p) for p in pts) - scenario["agents"]["radius"]


def measure(path, controller, seeds):
    kind = os.path.basename(path).split("-")[0]
    through, all_through, pass_steps, entrapped, every, at_once, gap = [], 0, [], 0, 0, [], np.inf
    for seed in range(1, seeds + 1):
        r = entrap.run(path, seed=seed, set=SETS[controller], trace=True)
        pos = r.trace["positions"]
        m = r.metrics
        gap = min(gap, smallest_gap(r.scenario, pos))
        if m["first_step_all_targets_entrapped_at_once"] != "never":
            entrapped += 1
            at_once.append(m["first_step_all_targets_entrapped_at_once"])
        every += m["first_step_every_target_entrapped_at_least_once"] != "never"
        if kind in EXIT:
            past = pos[:, :, 0] > EXIT[kind]
            through.append(past[-1].mean())
            if past[-1].all():
                all_through += 1
                # The step after which every agent stays past the exit.
                last_out = np.nonzero(~past.all(axis=1))[0]
                pass_steps.append(int(last_out[-1]) + 1 if len(last_out) else 0)
    return {
        "through": np.mean(through) if through else None,
        "all_through": all_through,
        "pass_median": np.median(pass_steps) if pass_steps else None,
        "entrapped": entrapped,
        "every": every,
        "at_once_median": np.median(at_once) if at_once else None,
        "gap": gap,
    }


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def main(argv):
    seeds = int(argv[1]) if len(argv) > 1 else 100
    names = argv[2:] or sorted(os.path.basename(p)[:-5] for p in glob.glob(os.path.join(HERE, "*.yaml")))
    # Doors and corridors by width, then the mazes, then the cup.
    def order(n):
        kind, _, w = n.partition("-")
        return (["door", "corridor", "serpentine", "rooms", "cup"].index(kind), float(w or 0))
    names.sort(key=order)
    start = time.time()
    print(f"entrap {entrap.__version__}: the narrow scenes, {seeds} seeds per scene and controller")
    print()
    print("| scene | controller | agents through (mean) | all through | step all through (median) | target(s) entrapped all at once "
          "| every target entrapped | first all at once (median step) | smallest body gap (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in names:
        path = os.path.join(HERE, name + ".yaml")
        for c in ("paper", "agent", "grn"):
            r = measure(path, c, seeds)
            passage = name.split("-")[0] in EXIT
            print(f"| {name} | {c} | {fmt(r['through'], '.2f')} | {str(r['all_through']) + '/' + str(seeds) if passage else '-'} "
                  f"| {fmt(r['pass_median'], 'g')} | {r['entrapped']}/{seeds} | {r['every']}/{seeds} | {fmt(r['at_once_median'], 'g')} "
                  f"| {r['gap']:.3g} |", flush=True)
    print()
    print(f"({time.time() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
