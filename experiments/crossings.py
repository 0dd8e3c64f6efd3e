#!/usr/bin/env python3
"""Counts the moves of a run that cross a wall or an obstacle, and the
agent bodies that overlap one.

Usage: experiments/crossings.py RUN_DIR [RUN_DIR ...]

Reads RUN_DIR/trace.csv and the resolved scenario in RUN_DIR/run.json and
tests every agent's and target's move (its position at step k to its
position at step k+1) as a segment against the arena walls, every circle
and every polygon edge. A move "touches" when the closed segment shares a
point with a closed obstacle (boundary included), and "crosses" when it
has points strictly inside one or outside the arena. An agent's body (a
disc of the scenario's agents.radius) "overlaps" when its centre is closer
than the radius to a wall or an obstacle at a recorded step (1e-6 m of
slack: trace.csv's rounding). This checker shares
no code with the simulator (its own geometry, from the files a run
writes), so it can audit any run folder. Prints one line per folder:
moves, moves that touch, moves that cross, agent positions whose body
overlaps, the smallest body clearance (metres from the body's surface),
and the worst offender; exit status 1 when any move crosses or any body
overlaps.
"""

import csv
import json
import math
import sys


def orient(a, b, c):
    o = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (o > 0) - (o < 0)


def on_box(a, b, p):
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def segments_touch(a, b, c, d):
    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 != o2 and o3 != o4:
        return True
    return ((o1 == 0 and on_box(a, b, c)) or (o2 == 0 and on_box(a, b, d))
            or (o3 == 0 and on_box(c, d, a)) or (o4 == 0 and on_box(c, d, b)))


def inside_polygon(v, p):
    inside = False
    n = len(v)
    for i in range(n):
        a, b = v[i - 1], v[i]
        if (a[1] > p[1]) != (b[1] > p[1]):
            xc = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if p[0] < xc:
                inside = not inside
    return inside


def segment_distance2(a, b, c):
    """Squared distance from point c to segment [a, b]."""
    abx, aby = b[0] - a[0], b[1] - a[1]
    l2 = abx * abx + aby * aby
    t = 0.0 if l2 == 0 else max(0.0, min(1.0, ((c[0] - a[0]) * abx + (c[1] - a[1]) * aby) / l2))
    qx, qy = a[0] + abx * t - c[0], a[1] + aby * t - c[1]
    return qx * qx + qy * qy


def midpoint_inside_polygon(v, a, b):
    # A segment that crosses an edge properly has interior points inside;
    # sample the pieces between its edge crossings.
    ts = [0.0, 1.0]
    for i in range(len(v)):
        c, d = v[i - 1], v[i]
        den = (b[0] - a[0]) * (d[1] - c[1]) - (b[1] - a[1]) * (d[0] - c[0])
        if den != 0:
            t = ((c[0] - a[0]) * (d[1] - c[1]) - (c[1] - a[1]) * (d[0] - c[0])) / den
            if 0 < t < 1:
                ts.append(t)
    ts.sort()
    for t0, t1 in zip(ts, ts[1:]):
        t = 0.5 * (t0 + t1)
        if inside_polygon(v, (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t)):
            return True
    return False


def clearance(obstacles, width, height, p):
    """Distance from p to the nearest wall or obstacle (negative inside)."""
    d = min(p[0], width - p[0], p[1], height - p[1])
    for o in obstacles:
        if "circle" in o:
            c, r = o["circle"]["center"], o["circle"]["radius"]
            d = min(d, math.hypot(p[0] - c[0], p[1] - c[1]) - r)
        else:
            v = o["polygon"]
            e = math.sqrt(min(segment_distance2(v[i - 1], v[i], p) for i in range(len(v))))
            d = min(d, -e if inside_polygon(v, p) else e)
    return d


def check(obstacles, width, height, a, b):
    """(touches, crosses) for the move a -> b."""
    touches = crosses = False
    for p in (a, b):
        if not (0 <= p[0] <= width and 0 <= p[1] <= height):
            return True, True
    for o in obstacles:
        if "circle" in o:
            c, r = o["circle"]["center"], o["circle"]["radius"]
            d2 = segment_distance2(a, b, c)
            if d2 <= r * r:
                touches = True
            if d2 < r * r:
                crosses = True
        else:
            v = o["polygon"]
            if any(segments_touch(a, b, v[i - 1], v[i]) for i in range(len(v))) or inside_polygon(v, a):
                touches = True
                if inside_polygon(v, a) or inside_polygon(v, b) or midpoint_inside_polygon(v, a, b):
                    crosses = True
    return touches, crosses


def audit(folder):
    with open(f"{folder}/run.json") as f:
        scenario = json.load(f)["scenario"]
    width, height = scenario["arena"]["width"], scenario["arena"]["height"]
    obstacles = scenario.get("obstacles", [])
    radius = scenario["agents"].get("radius", 0.0)
    last = {}
    moves = touching = crossing = overlapping = 0
    worst = None
    least = math.inf
    with open(f"{folder}/trace.csv") as f:
        for row in csv.DictReader(f):
            key = (row["kind"], row["id"])
            p = (float(row["x"]), float(row["y"]))
            step = int(row["step"])
            if row["kind"] == "agent":
                gap = clearance(obstacles, width, height, p) - radius
                least = min(least, gap)
                if gap < -1e-6:
                    overlapping += 1
                    if worst is None:
                        worst = f"agent {row['id']}'s body overlaps by {-gap:.6f} m at step {step} ({p[0]:.6f}, {p[1]:.6f})"
            if key in last:
                q = last[key]
                moves += 1
                t, c = check(obstacles, width, height, q, p)
                touching += t
                crossing += c
                if c and worst is None:
                    worst = f"{row['kind']} {row['id']} from ({q[0]:.6f}, {q[1]:.6f}) at step {step - 1} to ({p[0]:.6f}, {p[1]:.6f})"
            last[key] = p
    print(f"{folder}: {moves} moves, {touching} touch a boundary, {crossing} cross one, {overlapping} bodies overlap one"
          f" (least body clearance {least:.6f} m)" + (f"; first: {worst}" if worst else ""))
    return crossing + overlapping


def main():
    if len(sys.argv) < 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    bad = 0
    for folder in sys.argv[1:]:
        try:
            bad += audit(folder)
        except (OSError, KeyError, ValueError) as e:
            print(f"crossings.py: {folder}: {e}", file=sys.stderr)
            return 2
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
