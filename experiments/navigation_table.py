#!/usr/bin/env python3
"""The geodesic navigation table (docs/results/experiments.md) from the folders of
experiments/reproduce_navigation.sh: per scene and target motion, for AGENT
direct, AGENT geodesic and GRN, the share of runs that entrapped every target
at once at some step, the mean first such step over those runs, and the mean
path length of the agents until then (over the same runs).

Usage: experiments/navigation_table.py runs/navigation
"""
import csv
import pathlib
import sys


def number(v):
    try:
        return float(v)
    except ValueError:
        return None


def main(root):
    rows = ["| scene | targets | method | all at once | first step | distance (m) | occupancy |", "|---|---|---|---|---|---|---|"]
    for folder in sorted(pathlib.Path(root).iterdir()):
        runs = folder / "runs.csv"
        if not runs.is_file():
            continue
        scene, _, motion = folder.name.rpartition("-")
        groups = {}
        with open(runs, newline="") as f:
            for r in csv.DictReader(f):
                method = "GRN" if r["controller"] == "grn" else "AGENT " + r["controller.agent.navigation"]
                # GRN ignores the navigation key: keep one of its two copies.
                if method == "GRN" and r["controller.agent.navigation"] != "direct":
                    continue
                groups.setdefault(method, []).append(r)
        for method in ("AGENT direct", "AGENT geodesic", "GRN"):
            rs = groups.get(method, [])
            if not rs:
                continue
            done = [r for r in rs if number(r["first_step_all_targets_entrapped_at_once"]) is not None]
            step = sum(number(r["first_step_all_targets_entrapped_at_once"]) for r in done) / len(done) if done else None
            dist = sum(number(r["mean_distance_to_entrap_all_m"]) for r in done) / len(done) if done else None
            occ = sum(number(r["mean_sector_occupancy"]) for r in rs) / len(rs)
            rows.append("| %s | %s | %s | %d %% | %s | %s | %.3f |" % (
                scene, motion, method, round(100 * len(done) / len(rs)), "-" if step is None else "%.0f" % step,
                "-" if dist is None else "%.0f" % dist, occ))
    print("\n".join(rows))


if __name__ == "__main__":
    if len(sys.argv) != 2 or not pathlib.Path(sys.argv[1]).is_dir():
        sys.exit("usage: experiments/navigation_table.py RUNS_DIR (the folder of experiments/reproduce_navigation.sh)")
    main(sys.argv[1])
