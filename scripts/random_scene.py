#!/usr/bin/env python3
"""Prints a random scenario (JSON, which is YAML) made to break the swept
moves: 5 to 15 obstacles, star-shaped polygons with thin spikes and small
circles, 40 agents at 4, 8 or 15 m/step with an a_max that turns in one
step, AGENT or GRN.

Usage: scripts/random_scene.py SEED > scene.yaml
Then:  build/entrap run scene.yaml --seed SEED --no-render -q --out DIR && experiments/crossings.py DIR
"""

import json
import math
import random
import sys


def scene(seed):
    r = random.Random(seed)
    obstacles = []
    for _ in range(r.randint(5, 15)):
        cx, cy = r.uniform(30, 170), r.uniform(30, 170)
        if r.random() < 0.3:
            obstacles.append({"circle": {"center": [cx, cy], "radius": r.uniform(0.05, 8)}})
            continue
        # Star-shaped about (cx, cy), hence simple; short radii make spikes.
        # Angles with gaps under pi, so that the polygon stays simple.
        n = r.randint(4, 9)
        angles = [2 * math.pi * (k + r.uniform(-0.4, 0.4)) / n for k in range(n)]
        points = []
        for a in angles:
            d = r.uniform(0.3, 20)
            points.append([cx + d * math.cos(a), cy + d * math.sin(a)])
        obstacles.append({"polygon": points})
    v = r.choice([4, 8, 15])
    controller = r.choice(["agent", "grn"])
    out = {"steps": 300, "arena": {"width": 200, "height": 200}, "obstacles": obstacles,
           "agents": {"count": 40, "clearance": 0.5, "v_limit": v, "a_max": 30},
           "targets": {"count": 2, "clearance": 8}, "controller": {"name": controller}}
    if controller == "grn":
        out["controller"]["grn"] = {"speed": 0.9 * v}
    return out


if __name__ == "__main__":
    print(json.dumps(scene(int(sys.argv[1]))))
