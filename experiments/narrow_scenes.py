#!/usr/bin/python3
"""Writes the narrow-scene family into scenarios/narrow/ (issue 35).

Usage: /usr/bin/python3 experiments/narrow_scenes.py   (from the checkout)

Scenes, each a plain scenario file (no preset: the defaults; `--set
preset=paper` gives the published form):
  door-W       a 4 m thick wall across a 200 x 120 m arena with one door W m
               wide; 12 agents on the left, one still target 58 m behind it
  corridor-W   a corridor 40 m long and W m wide through a block across a
               240 x 120 m arena; the still target 60 m past its end
  serpentine-W maze-serpentine with its three 70 m gaps narrowed to W m
  rooms-W      maze-rooms with its four 30 m doors narrowed to W m
  cup          a cup 48 m wide inside and 80 m deep opening toward the
               swarm, two still targets behind its base
Every scene's agents are the built-ins' (12 discs of 0.5 m, 4 m/step,
a_max 1); the mazes keep their Levy targets. experiments/narrow_table.py
runs the table.
"""
import os

DOORS = [4, 6, 8, 10, 15, 20, 30]
MAZES = [8, 10, 15, 24]
HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenarios", "narrow")

AGENTS = "  count: 12\n  region: {min: [%s, %s], max: [%s, %s]}\n  min_spacing: 6\n  v_limit: 4\n  a_max: 1\n"


def poly(points):
    return "  - polygon: [" + ", ".join("[%g, %g]" % p for p in points) + "]\n"


def rect(x0, y0, x1, y1):
    return poly([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


def passage(kind, w, x0, x1, width, target_x, what):
    """A wall block from x0 to x1 across a width x 120 m arena with a gap of w m at y = 60."""
    lo, hi = 60 - w / 2, 60 + w / 2
    return ("name: %s-%g\ndescription: Narrow scenes (issue 35) - %s, 12 agents on the left, one still target %g m behind it\n"
            "steps: 1000\nseed: 1\narena: {width: %g, height: 120}\nobstacles:\n" % (kind, w, what % w, target_x - x1, width)
            + rect(x0, 0, x1, lo) + rect(x0, hi, x1, 120)
            + "agents:\n" + AGENTS % (10, 20, 60, 100)
            + "targets:\n  positions: [[%g, 60]]\n  motion: stationary\ncontroller:\n  name: agent\n" % target_x)


def door(w):
    return passage("door", w, 98, 102, 200, 160, "a 4 m wall with one door %g m wide")


def corridor(w):
    return passage("corridor", w, 100, 140, 240, 200, "a corridor 40 m long and %g m wide")


def serpentine(w):
    return ("name: serpentine-%g\ndescription: Narrow scenes (issue 35) - maze-serpentine with its gaps narrowed from 70 m to %g m\n"
            "steps: 2500\nseed: 1\narena: {width: 300, height: 300}\nobstacles:\n" % (w, w)
            + rect(0, 72, 300 - w, 78) + rect(w, 147, 300, 153) + rect(0, 222, 300 - w, 228)
            + "agents:\n" + AGENTS % (20, 10, 130, 60)
            + "targets:\n  count: 2\n  motion: levy\n  speed: 1.8\n  clearance: 20\n  region: {min: [40, 248], max: [260, 280]}\n"
            "controller:\n  name: agent\n")


def rooms(w):
    h = w / 2
    walls = (rect(147, 0, 153, 75 - h) + rect(147, 75 + h, 153, 225 - h) + rect(147, 225 + h, 153, 300)
             + rect(0, 147, 75 - h, 153) + rect(75 + h, 147, 147, 153) + rect(153, 147, 225 - h, 153) + rect(225 + h, 147, 300, 153))
    return ("name: rooms-%g\ndescription: Narrow scenes (issue 35) - maze-rooms with its doors narrowed from 30 m to %g m\n"
            "steps: 2500\nseed: 1\narena: {width: 300, height: 300}\nobstacles:\n" % (w, w) + walls
            + "agents:\n" + AGENTS % (15, 15, 110, 110)
            + "targets:\n  positions: [[195, 260], [260, 195]]\n  motion: levy\n  speed: 1.8\n  clearance: 20\ncontroller:\n  name: agent\n")


def cup():
    return ("name: cup\ndescription: Narrow scenes (issue 35) - a cup 48 m wide and 80 m deep opening toward 12 agents, "
            "two still targets behind its base\nsteps: 1500\nseed: 1\narena: {width: 250, height: 250}\nobstacles:\n"
            + rect(95, 150, 155, 156) + rect(95, 70, 101, 150) + rect(149, 70, 155, 150)
            + "agents:\n" + AGENTS % (90, 15, 160, 60)
            + "targets:\n  positions: [[105, 200], [145, 200]]\n  motion: stationary\ncontroller:\n  name: agent\n")


def main():
    os.makedirs(HERE, exist_ok=True)
    files = {}
    for w in DOORS:
        files["door-%g.yaml" % w] = door(w)
        files["corridor-%g.yaml" % w] = corridor(w)
    for w in MAZES:
        files["serpentine-%g.yaml" % w] = serpentine(w)
        files["rooms-%g.yaml" % w] = rooms(w)
    files["cup.yaml"] = cup()
    for name, text in files.items():
        with open(os.path.join(HERE, name), "w") as f:
            f.write(text)
    print("wrote %d scenes into scenarios/narrow/" % len(files))


if __name__ == "__main__":
    main()
