#!/usr/bin/python3
"""The narrow scenes made harder (issue 35's review): more agents through the
same door, a moving target, half the opening. 50 seeds each, the defaults;
the columns of experiments/narrow_table.py (agents through, runs with all
through, median step all through, runs entrapped, smallest body gap).

Usage (after scripts/build.sh): PYTHONPATH=build/python /usr/bin/python3 experiments/narrow_break.py
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import narrow_table as nt  # noqa: E402

cases = [
    ("door-8", {"agents.count": 24}, "24 agents"),
    ("door-6", {"agents.count": 24}, "24 agents"),
    ("corridor-8", {"agents.count": 24}, "24 agents"),
    ("door-4", {"agents.count": 24}, "24 agents"),
    ("door-8", {"targets.motion": "levy", "targets.clearance": 10, "targets.speed": 1.8}, "Levy target"),
    ("door-8", {"agents.count": 48, "agents.min_spacing": 4}, "48 agents"),
    ("corridor-4", {"agents.count": 24}, "24 agents"),
]
for name, sets, what in cases:
    nt.SETS["x"] = sets
    r = nt.measure(os.path.join(nt.HERE, name + ".yaml"), "x", 50)
    print(f"| {name} | {what} | {nt.fmt(r['through'], '.2f')} | {r['all_through']}/50 | {nt.fmt(r['pass_median'], 'g')} | {r['entrapped']}/50 | {r['gap']:.3g} |", flush=True)
