#!/usr/bin/python3
"""The learned Seq decision against the rules it could replace (issue 41).

Usage (after experiments/train_mlp.sh and experiments/train_linear.sh):
  /usr/bin/python3 experiments/learned_table.py [SEEDS [FIRST_SEED [SCENE ...]]]

SEEDS seeds per scene and variant (default 100) from FIRST_SEED (default
1001: the training used seeds 1 to 10, so these are held out). SCENEs are
the names below (default: all). The training family is the first three
scenes; the rest were kept out of training. Variants:
  paper     `preset: paper`, the published rule
  seq       the Seq decision alone with Eq. 10's default weights (a = 1, b = 20):
            the network the training started from decides as this does
  tuned     the Seq decision alone with a and b tuned on the training family
            (scenarios/models/agent-linear-tuned.yaml, experiments/train_linear.sh)
  learned   the network (scenarios/models/agent-mlp.yaml, experiments/train_mlp.sh)
  defaults  the entrap defaults: the Seq decision with the share rule (issue 36)
  grn       GRN (agents.a_max 8, as in docs/results/experiments.md; not on
            the E-puck2 arena, which has no GRN setting, nor on the
            1000-agent crowd, where one run takes minutes)
ONLY=name,name runs only those variants; MODEL=FILE another network.
Per scene, a markdown table: a row per indicator (the paper's six, the
fraction of steps with every target entrapped, the decision switches and
the wall contacts), a column per variant, mean [95 % bootstrap interval]
(and the runs with a value for the first-step indicators), as `entrap
compare` aggregates them. Runs `entrap compare` (ENTRAP=PATH for another
build) into runs/learned/; prints the time taken.
"""
import csv
import os
import subprocess
import sys
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
ENTRAP = os.environ.get("ENTRAP", os.path.join(ROOT, "build", "entrap"))
MODEL = os.environ.get("MODEL", os.path.join(ROOT, "scenarios", "models", "agent-mlp.yaml"))
TUNED = os.path.join(ROOT, "scenarios", "models", "agent-linear-tuned.yaml")
D = "controller.agent.decision."
# (name, scenario, in training[, --set ...])
SCENES = [
    ("paper-moving", "paper-two-targets", True),
    ("paper-still", os.path.join(ROOT, "scenarios", "allocation", "paper-still.yaml"), True),
    # (Made to break it: priorities, a factor training never varied.)
    ("paper-still-priorities", os.path.join(ROOT, "scenarios", "allocation", "paper-still.yaml"), False, ["targets.priorities=[2, 0]"]),
    ("crowd-200-10", os.path.join(ROOT, "bench", "crowd-200-10.yaml"), True),
    ("maze-serpentine", "maze-serpentine", False),
    ("rooms-10", os.path.join(ROOT, "scenarios", "narrow", "rooms-10.yaml"), False),
    # (Made to break it: the rooms' doors narrowed further, 8 m.)
    ("rooms-8", os.path.join(ROOT, "scenarios", "narrow", "rooms-8.yaml"), False),
    ("serpentine-8", os.path.join(ROOT, "scenarios", "narrow", "serpentine-8.yaml"), False),
    ("three-distances", os.path.join(ROOT, "scenarios", "allocation", "serpentine-three.yaml"), False),
    ("epuck-arena", "epuck-arena", False),
    ("crowd-1000-50", os.path.join(ROOT, "scenarios", "allocation", "crowd-1000-50.yaml"), False),
]
# name: (controller, [--set ...], [--overlay ...])
VARIANTS = {
    "paper": ("agent", ["preset=paper"], []),
    "seq": ("agent", [D + "allocation=seq", D + "damping=0"], []),
    "tuned": ("agent", [], [TUNED]),
    "learned": ("agent", [], [MODEL]),
    "defaults": ("agent", [], []),
    "grn": ("grn", ["agents.a_max=8"], []),
}
ROWS = [
    ("first_step_one_target_entrapped", "first step one target entrapped", True),
    ("first_step_all_targets_entrapped_at_once", "first step every target entrapped at once", True),
    ("mean_distance_to_entrap_all_m", "mean distance to entrap every target (m)", False),
    ("fraction_of_steps_all_targets_entrapped", "fraction of steps every target entrapped", False),
    ("mean_sector_occupancy", "mean sector occupancy", False),
    ("mean_grouping_imbalance", "grouping imbalance", False),
    ("min_inter_agent_distance_m", "minimum inter-agent distance (m)", False),
    ("mean_velocity_correlation", "mean velocity correlation", False),
    ("decision_switches_per_agent_per_100_steps", "decision switches per agent per 100 steps", False),
    ("contacts", "moves stopped at a wall (contacts)", False),
]


def number(x):
    x = float(x)
    return "%.3g" % x if abs(x) < 10 else "%.0f" % x


def compare(scene, scenario, variant, seeds, first, scene_sets):
    controller, sets, overlays = VARIANTS[variant]
    sets = scene_sets + sets
    out = os.path.join(ROOT, "runs", "learned", scene, variant)
    args = [ENTRAP, "compare", scenario, "--controllers", controller, "--seeds", str(seeds), "--first-seed", str(first),
            "--no-replay", "-q", "--out", out]
    for s in sets:
        args += ["--set", s]
    for o in overlays:
        args += ["--overlay", o]
    subprocess.run(["rm", "-rf", out], check=True)
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    rows = {}
    with open(os.path.join(out, "aggregate.csv")) as f:
        for r in csv.DictReader(f):
            rows[r["indicator"]] = r
    return rows


def cell(r, counted):
    if r is None or int(r["runs_with_value"]) == 0:
        return "never"
    text = "%s [%s, %s]" % (number(r["mean"]), number(r["ci95_lo"]), number(r["ci95_hi"]))
    return text + (" (%s)" % r["runs_with_value"] if counted else "")


def main():
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    first = int(sys.argv[2]) if len(sys.argv) > 2 else 1001
    names = sys.argv[3:] or [s[0] for s in SCENES]
    only = [v for v in os.environ.get("ONLY", "").split(",") if v] or list(VARIANTS)
    for v in only:
        if v not in VARIANTS:
            sys.exit("learned_table.py: unknown variant %s (allowed: %s)" % (v, ", ".join(VARIANTS)))
    for p in (MODEL, TUNED):
        if not os.path.exists(p):
            sys.exit("learned_table.py: %s is missing: run experiments/train_mlp.sh and experiments/train_linear.sh" % p)
    started = time.time()
    for scene, scenario, trained, *scene_sets in SCENES:
        scene_sets = scene_sets[0] if scene_sets else []
        if scene not in names:
            continue
        variants = [v for v in only if not (v == "grn" and scene in ("epuck-arena", "crowd-1000-50"))]
        t0 = time.time()
        results = {v: compare(scene, scenario, v, seeds, first, scene_sets) for v in variants}
        print("\n### %s (%s; seeds %d to %d, %.0f s)\n" % (scene, "training family, held-out seeds" if trained else "kept out of training",
                                                         first, first + seeds - 1, time.time() - t0))
        print("| indicator | " + " | ".join(variants) + " |")
        print("|---" * (len(variants) + 1) + "|")
        for key, label, counted in ROWS:
            print("| %s | " % label + " | ".join(cell(results[v].get(key), counted) for v in variants) + " |")
        sys.stdout.flush()
    print("\nlearned_table.py: %.0f s" % (time.time() - started))


if __name__ == "__main__":
    main()
