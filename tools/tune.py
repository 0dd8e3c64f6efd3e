#!/usr/bin/env python3
"""Provisional tuning sweep on paper-two-targets, for any controller.

Usage (from the repository root, after scripts/build.sh):
    python3 tools/tune.py SEEDS [key.path=value ...]

(for GRN: python3 tools/tune.py 8 controller.name=grn agents.a_max=8 ...)

Runs `build/entrap run paper-two-targets` for seeds 1..SEEDS with the given
--set overrides and prints, over the seeds: how many runs had both targets
entrapped at the same step (all 6 sectors of radius 32 m occupied), the
median first such step, the mean number of such steps, decision switches per
agent per 100 steps, the smallest inter-agent distance, the mean sector
occupancy, and the fraction of steps (after step 200) with a 6/6 split.
It produced the tuning tables in docs/agent.md and docs/grn.md and is kept
to reproduce them. For new comparisons use `entrap compare`, whose
indicators (docs/indicators.md) are the maintained ones.
"""
import csv, sys, math, collections, subprocess, statistics, itertools
def analyse(path, R=32.0, S=6):
    by = collections.defaultdict(list)
    with open(path) as f:
        for r in csv.DictReader(f): by[int(r['step'])].append(r)
    prev = {}; switches = 0; both = 0; first_one = None; first_all = None; mind = 1e9; occs=[]; bal=0
    for s in sorted(by):
        ags = [r for r in by[s] if r['kind']=='agent']; tgs = [r for r in by[s] if r['kind']=='target']
        for a in ags:
            if a['id'] in prev and prev[a['id']] != a['target'] and prev[a['id']] != '-1': switches += 1
            prev[a['id']] = a['target']
        P = [(float(a['x']), float(a['y'])) for a in ags]
        for i in range(len(P)):
            for j in range(i+1, len(P)): mind = min(mind, math.dist(P[i], P[j]))
        full = []
        for t in tgs:
            tx, ty = float(t['x']), float(t['y']); occ = set()
            for (x, y) in P:
                if math.hypot(x-tx, y-ty) < R: occ.add(int((math.atan2(y-ty, x-tx) % (2*math.pi)) / (2*math.pi/S)) % S)
            full.append(len(occ) == S); occs.append(len(occ))
        if s>=200:
            cnt=collections.Counter(int(a['target']) for a in ags); bal += (sorted(cnt.values())==[6,6])
        if any(full) and first_one is None: first_one = s
        if all(full):
            both += 1
            if first_all is None: first_all = s
    return dict(occ=statistics.mean(occs)/S, bal=bal/(len(by)-200), switches=switches, both=both, first_one=first_one, first_all=first_all, mind=mind)
sets = sys.argv[2:]
seeds = range(1, int(sys.argv[1])+1)
res = []
for seed in seeds:
    cmd = ['./build/entrap','run','-q','--out','/tmp/sw','--seed',str(seed)] + sum([['--set', s] for s in sets], [])
    subprocess.run(cmd, check=True)
    res.append(analyse('/tmp/sw/trace.csv'))
fa = [r['first_all'] for r in res if r['first_all'] is not None]
print(' '.join(sets) or 'defaults', '| entrapped-all runs %d/%d' % (len(fa), len(res)),
      'median first_all', statistics.median(fa) if fa else None,
      'mean both-steps %.0f' % statistics.mean(r['both'] for r in res),
      'switches/agent/100 %.2f' % (statistics.mean(r['switches'] for r in res)/12/10),
      'min dist %.1f' % min(r['mind'] for r in res), 'occupancy %.2f' % statistics.mean(r['occ'] for r in res), 'balanced %.2f' % statistics.mean(r['bal'] for r in res))
