#!/usr/bin/python3
"""How many agents pass a door, against its width: a baseline for issue 35.

Usage (after scripts/build.sh): PYTHONPATH=build/python /usr/bin/python3 experiments/narrow_doors.py [SEEDS [WIDTHS...]]
CONTROLLERS="agent paper paper-geodesic grn" (the default) chooses the rows:
agent (the defaults), agent-direct (the defaults with direct
navigation), paper (preset: paper), paper-geodesic (preset: paper
with geodesic navigation), grn.

The scene: a 200 x 120 m arena cut by a 4 m thick wall at x = 98 to 102
with one door of the given width centred at y = 60; 12 agents start on the
left (x 10 to 60), one still target sits on the right at (160, 60). For
AGENT (direct, and with geodesic navigation) and GRN (with agents.a_max 8,
as docs/results/experiments.md) over
SEEDS seeds (default 20) of 1000 steps, it prints per width: the mean
fraction of agents on the right of the wall at the end, the runs in which
every agent got through, the runs that entrapped the target (all sectors
occupied at once at some step), and the smallest distance from an agent's
centre to a wall or the door's sides seen in any run (metres; an agent is a
disc of 0.5 m, so below 0.5 its body overlaps the wall).
"""
import os
import sys

import numpy as np

import entrap

WALL_X0, WALL_X1, DOOR_Y = 98.0, 102.0, 60.0


def scene(width, controller):
    lo, hi = DOOR_Y - width / 2, DOOR_Y + width / 2
    s = {
        "name": "door-%g" % width,
        "steps": 1000,
        "arena": {"width": 200, "height": 120},
        "obstacles": [
            {"polygon": [[WALL_X0, 0], [WALL_X1, 0], [WALL_X1, lo], [WALL_X0, lo]]},
            {"polygon": [[WALL_X0, hi], [WALL_X1, hi], [WALL_X1, 120], [WALL_X0, 120]]},
        ],
        "agents": {"count": 12, "region": {"min": [10, 20], "max": [60, 100]}, "min_spacing": 6, "v_limit": 4, "a_max": 1},
        "targets": {"positions": [[160, 60]], "motion": "stationary"},
        "controller": {"name": "grn" if controller == "grn" else "agent"},
    }
    if controller == "grn":
        s["agents"]["a_max"] = 8
    if controller.startswith("paper"):
        s["preset"] = "paper"
    if controller == "paper-geodesic":
        s["controller"]["agent"] = {"navigation": "geodesic"}
    if controller == "agent-direct":
        s["controller"]["agent"] = {"navigation": "direct"}
    return s


def wall_distance(p, width):
    """Distance from points p (n, 2) to the two wall pieces (metres)."""
    lo, hi = DOOR_Y - width / 2, DOOR_Y + width / 2
    out = np.full(len(p), np.inf)
    for y0, y1 in ((0.0, lo), (hi, 120.0)):
        dx = np.maximum(np.maximum(WALL_X0 - p[:, 0], p[:, 0] - WALL_X1), 0.0)
        dy = np.maximum(np.maximum(y0 - p[:, 1], p[:, 1] - y1), 0.0)
        out = np.minimum(out, np.hypot(dx, dy))
    return out


def measure(width, controller, seeds):
    through, all_through, entrapped, closest = [], 0, 0, np.inf
    for seed in range(1, seeds + 1):
        r = entrap.run(scene(width, controller), seed=seed, trace=True)
        pos = r.trace["positions"]  # (steps + 1, agents, 2)
        right = pos[-1, :, 0] > WALL_X1
        through.append(right.mean())
        all_through += bool(right.all())
        entrapped += r.metrics["first_step_all_targets_entrapped_at_once"] != "never"
        closest = min(closest, float(wall_distance(pos.reshape(-1, 2), width).min()))
    return np.mean(through), all_through, entrapped, closest


def main(argv):
    seeds = int(argv[1]) if len(argv) > 1 else 20
    widths = [float(w) for w in argv[2:]] or [4, 6, 8, 10, 15, 20, 24, 30]
    controllers = os.environ.get("CONTROLLERS", "agent paper paper-geodesic grn").split()
    print(f"entrap {entrap.__version__}: a door in a wall, 12 agents, a still target behind it, {seeds} seeds of 1000 steps")
    print("| door (m) | controller | agents through (mean) | runs with all through | runs entrapped | closest centre to a wall (m) |")
    print("|---|---|---|---|---|---|")
    for w in widths:
        for c in controllers:
            frac, full, ent, close = measure(w, c, seeds)
            print(f"| {w:g} | {c} | {frac:.2f} | {full}/{seeds} | {ent}/{seeds} | {close:.3g} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
