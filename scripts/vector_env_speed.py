#!/usr/bin/python3
"""Env-steps per second of entrap.env.VectorEnv against single ParallelEnvs
stepped from a Python loop, on the paper's scene (12 agents), and the cost
per agent-step against the C++ step alone.

Usage (after scripts/build.sh): PYTHONPATH=build/python /usr/bin/python3 scripts/vector_env_speed.py [THREADS [REPS]]

For B = 1, 16, 256 and 4096: the median over REPS (default 5) of timed
blocks of steps (random actions drawn beforehand, episodes auto-reset), in
env-steps per second (one env-step: one env advanced one step), for the
VectorEnv with THREADS threads (default 0: every usable core) and for B
ParallelEnvs in a loop (up to B = 256; the loop's rate does not depend on
B). Then the VectorEnv's nanoseconds per agent-step at B = 4096 next to
build/bench/entrap_step_time paper's (the C++ step without Python).
"""
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import entrap
from entrap.env import ParallelEnv, VectorEnv


def vector_rate(B, threads, reps, steps):
    v = VectorEnv("paper-two-targets", num_envs=B, threads=threads)
    v.reset(seed=1)
    actions = np.random.default_rng(0).uniform(-4, 4, size=(steps, B, v.num_agents, 2))
    rates = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for k in range(steps):
            v.step(actions[k])
        rates.append(B * steps / (time.perf_counter() - t0))
    return statistics.median(rates)


def loop_rate(B, reps, steps):
    envs = [ParallelEnv("paper-two-targets") for _ in range(B)]
    for b, e in enumerate(envs):
        e.reset(seed=1 + b)
    names = envs[0].possible_agents
    actions = np.random.default_rng(0).uniform(-4, 4, size=(steps, B, len(names), 2))
    rates = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for k in range(steps):
            for b, e in enumerate(envs):
                if not e.agents:
                    e.reset(seed=1 + b)
                e.step({a: actions[k, b, i] for i, a in enumerate(names)})
        rates.append(B * steps / (time.perf_counter() - t0))
    return statistics.median(rates)


def main(argv):
    threads = int(argv[1]) if len(argv) > 1 else 0
    reps = int(argv[2]) if len(argv) > 2 else 5
    print(f"entrap {entrap.__version__}, VectorEnv threads={threads}, median of {reps} blocks")
    print("| B | VectorEnv env-steps/s | Python loop env-steps/s | ratio |")
    print("|---|---|---|---|")
    rows = {}
    for B in (1, 16, 256, 4096):
        steps = max(20, 20000 // B)
        vec = vector_rate(B, threads, reps, min(steps, 400))
        loop = loop_rate(min(B, 256), reps, max(4, min(steps, 4000 // min(B, 256)))) if B <= 256 else None
        rows[B] = vec
        print(f"| {B} | {vec:,.0f} | {loop:,.0f} | {vec / loop:.1f} |" if loop else f"| {B} | {vec:,.0f} | (not run) | |")
    ns_vec = 1e9 / (rows[4096] * 12)
    step_time = os.path.join(os.path.dirname(entrap.entrap_program()), "bench", "entrap_step_time")
    if os.path.exists(step_time):
        t = threads if threads > 0 else (os.cpu_count() or 1)
        fastest, median = subprocess.run([step_time, "paper", "2000", "1"], capture_output=True, text=True).stdout.split()
        print(f"per agent-step at B = 4096: VectorEnv {ns_vec:.0f} ns with {t} threads ({ns_vec * t:.0f} ns of thread time); "
              f"entrap_step_time paper (1 thread, the step alone): median {median} ns, fastest {fastest} ns")
    else:
        print(f"per agent-step at B = 4096: VectorEnv {ns_vec:.0f} ns (no {step_time} to compare)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
