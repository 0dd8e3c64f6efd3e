#!/usr/bin/env python3
"""Cost per step of a controller written in Python against the C++ AGENT.

Usage: PYTHONPATH=build/python /usr/bin/python3 scripts/python_speed.py
Prints, for 12, 1,000 and 100,000 agents in open arenas of the benchmark's
density, the median seconds per step (of 5 timings) of: AGENT in C++; a
vectorised Python controller ("nearest": every agent at v_limit toward its
nearest target, numpy only, no per-agent loop); and the bindings' overhead
on the paper's run (the whole 1000-step run through entrap.run against
stepping it with sim.step(1000)).
"""

import statistics
import time

import numpy as np

import entrap


@entrap.register_controller("speed-nearest", "every agent toward its nearest target (numpy)")
class Nearest(entrap.Controller):
    def commands(self, obs):
        d = obs.target_positions[None, :, :] - obs.positions[:, None, :]
        nearest = np.argmin((d ** 2).sum(axis=2), axis=1)
        to = d[np.arange(len(obs.ids)), nearest]
        v = to / np.maximum(np.linalg.norm(to, axis=1, keepdims=True), 1e-9) * obs.v_limit
        return v, obs.target_ids[nearest]


def per_step(controller, agents, steps):
    side = 460.0 * (agents / 300.0) ** 0.5 if agents > 12 else 250.0
    scene = {"arena": {"width": side, "height": side}, "agents": {"count": agents, "min_spacing": 2},
             "targets": {"count": 10 if agents > 12 else 2}, "controller": {"name": controller}}
    sim = entrap.load(scene, seed=1)
    sim.step(2)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        sim.step(steps)
        times.append((time.perf_counter() - t0) / steps)
    return statistics.median(times)


def main():
    for agents, steps in [(12, 200), (1000, 20), (100000, 2)]:
        cpp = per_step("agent", agents, steps)
        py = per_step("speed-nearest", agents, steps)
        print(f"{agents:7d} agents: AGENT (C++) {cpp * 1e3:9.3f} ms/step, Python nearest {py * 1e3:9.3f} ms/step, ratio {py / cpp:6.2f}")
    t = []
    for _ in range(5):
        t0 = time.perf_counter(); entrap.run("paper-two-targets", seed=1); t1 = time.perf_counter()
        sim = entrap.load("paper-two-targets", seed=1); sim.step(1000); t2 = time.perf_counter()
        t.append((t1 - t0, t2 - t1))
    print(f"paper run: entrap.run {statistics.median(x for x, _ in t) * 1e3:.2f} ms, load + step(1000) {statistics.median(y for _, y in t) * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
