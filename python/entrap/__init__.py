"""entrap: adaptive grouping entrapping of multiple targets by swarms.

The C++ simulator, the AGENT and GRN controllers and the paper's indicators,
from Python::

    import entrap
    sim = entrap.load("paper-two-targets", seed=1)
    sim.step(100)
    sim.state["positions"]          # (agents, 2) numpy array, metres
    sim.metrics()                   # the indicators so far, as metrics.json
    result = entrap.run("paper-two-targets", seed=1, trace=True)
    table = entrap.compare("paper-two-targets", ["agent", "grn"], seeds=20,
                           set={"grn:agents.a_max": 8})

A controller of your own, in Python (see docs/reference/python.md)::

    @entrap.register_controller("nearest")
    class Nearest(entrap.Controller):
        parameters = {"gain": 1.0}
        def commands(self, obs):
            ...
            return velocities, targets

All C++ work runs with the GIL released; results are bit-identical to the
`entrap` command's for the same scenario and seed.
"""

import sys
from types import SimpleNamespace

try:
    import numpy as np
except ImportError:
    raise ImportError(
        "entrap needs numpy, which this Python (%s) cannot import: install it (Debian: apt-get install python3-numpy; "
        "in a venv: pip install numpy, or make the venv with --system-site-packages)" % sys.executable) from None

try:
    from ._entrap import ScenarioError, Simulation, __version__, builtin_scenarios, controllers
    from . import _entrap
except ImportError as e:
    raise ImportError(
        "entrap's C++ module does not load in this Python (%s, %s): %s. The module is built for one Python: "
        "use the one that built it (scripts/build.sh builds for /usr/bin/python3), or install entrap with this "
        "Python's pip (pip install --no-build-isolation .)" % (sys.executable, sys.version.split()[0], e)) from None

from .models import SeqModel, load_model

__all__ = ["Controller", "ScenarioError", "Simulation", "SeqModel", "builtin_scenarios", "compare", "controllers", "load",
           "load_model", "register_controller", "run", "__version__"]


def _frame(columns):
    """A DataFrame of `columns` (pandas), or a Table of numpy arrays."""
    from .data import Table, has_pandas
    table = Table((k, np.asarray(v)) for k, v in columns.items())
    return table.to_pandas() if has_pandas() else table


class RunResult(SimpleNamespace):
    """What run() returns; to_pandas() gives its metrics as a one-row table
    and its trace (with trace=True) in trace.csv's long form: step, kind,
    id, x, y, vx, vy, target (the targets' rows without velocities: NaN)."""

    def to_pandas(self):
        metrics = _frame({k: [v] for k, v in self.metrics.items() if not isinstance(v, (dict, list))})
        trace = None
        if getattr(self, "trace", None) is not None:
            t = self.trace
            steps, n = t["committed"].shape
            nt = t["targets"].shape[1]
            rows = n + nt
            step = np.repeat(np.arange(steps), rows)
            kind = np.tile(np.array(["agent"] * n + ["target"] * nt), steps)
            ident = np.tile(np.concatenate([np.arange(n), np.arange(nt)]), steps)
            xy = np.concatenate([t["positions"], t["targets"]], axis=1).reshape(-1, 2)
            v = np.concatenate([t["velocities"], np.full((steps, nt, 2), np.nan)], axis=1).reshape(-1, 2)
            committed = np.concatenate([t["committed"].astype(float), np.full((steps, nt), np.nan)], axis=1).reshape(-1)
            trace = _frame({"step": step, "kind": kind, "id": ident, "x": xy[:, 0], "y": xy[:, 1], "vx": v[:, 0], "vy": v[:, 1],
                            "target": committed})
        return SimpleNamespace(metrics=metrics, trace=trace)


class CompareResult(dict):
    """What compare() returns (the dict), with to_pandas(): `runs`,
    `aggregate` and `tests` as tables with the columns of the compare
    folder's runs.csv, aggregate.csv and tests.csv."""

    def to_pandas(self):
        runs = self["runs"]
        keys = [k for k, v in runs[0].items() if k not in ("controller", "seed") and not isinstance(v, (dict, list))] if runs else []
        cols = {"controller": [r["controller"] for r in runs], "seed": [r["seed"] for r in runs]}
        for k in keys:
            cols[k] = [r[k] if isinstance(r.get(k), (int, float)) and not isinstance(r.get(k), bool) else np.nan for r in runs]
        agg = {c: [] for c in ("indicator", "controller", "runs_with_value", "mean", "median", "ci95_lo", "ci95_hi")}
        for ind, per in self.get("aggregate", {}).items():
            for c, a in per.items():
                ci = a.get("ci95", [np.nan, np.nan])
                for k, v in (("indicator", ind), ("controller", c), ("runs_with_value", a["runs_with_value"]),
                             ("mean", a.get("mean", np.nan)), ("median", a.get("median", np.nan)), ("ci95_lo", ci[0]), ("ci95_hi", ci[1])):
                    agg[k].append(v)
        tests = {c: [] for c in ("indicator", "controller_a", "controller_b", "u", "z", "p_two_sided")}
        for ind, per in self.get("tests", {}).items():
            for pair, t in per.items():
                a, b = pair.split(" vs ")
                for k, v in (("indicator", ind), ("controller_a", a), ("controller_b", b), ("u", t["u"]), ("z", t["z"]), ("p_two_sided", t["p"])):
                    tests[k].append(v)
        return SimpleNamespace(runs=_frame(cols), aggregate=_frame(agg), tests=_frame(tests))


def report(*folders, out=None):
    """The figures and report.md of experiments/report.py for a compare
    folder (and run folders), tune folders or a sweep folder, written into
    `out` (default: report/ in the first folder); returns that folder.
    Needs matplotlib (Debian: python3-matplotlib)."""
    try:
        from . import figures as _report
    except ImportError as e:
        raise ImportError("entrap.report needs matplotlib (Debian: apt-get install python3-matplotlib): %s" % e) from None
    return _report.report(*folders, out=out)


def load(scenario="paper-two-targets", seed=None, set=None, threads=1):
    """A Simulation of `scenario` (a built-in name, a file path, or a dict in
    the scenario format) with `seed` (default: the scenario's), after the
    `set` overrides ({"agents.count": 40, ...}, as `--set`). Bad input
    raises ScenarioError with the scenario file's one-line message."""
    return Simulation(scenario, seed, set, threads)


def run(scenario="paper-two-targets", seed=None, set=None, trace=False):
    """One whole run. Returns a namespace with `metrics` (the dict that
    metrics.json holds for the same run), `hash` (run.json's final state
    hash, as an int), `seed`, `scenario` (resolved), and with trace=True
    `trace`: positions and velocities (steps + 1, agents, 2), committed
    (steps + 1, agents) and targets (steps + 1, targets, 2), by agent id."""
    out = _entrap._run(scenario, seed, set, trace)
    return RunResult(**out)


def compare(scenario="paper-two-targets", controllers=("agent", "grn"), seeds=20, first_seed=1, set=None, threads=0):
    """Every controller on seeds first_seed .. first_seed + seeds - 1 (the
    same targets per seed), as `entrap compare`: a dict with "runs" (one
    summary per run), "aggregate" (per indicator and controller: mean,
    median, 95 % bootstrap interval, runs with a value) and "tests"
    (Mann-Whitney U between controllers). Keys of `set` may name one
    controller ("grn:agents.a_max")."""
    return CompareResult(_entrap._compare(scenario, list(controllers), seeds, first_seed, set, threads))


def write_replay(path, scenario="paper-two-targets", seed=None, set=None):
    """Runs `scenario` and writes its replay page (the self-contained HTML
    page of `entrap run`, see docs/guides/render.md) to `path`; returns `path`. In
    a notebook: IPython.display.IFrame(path, width=900, height=650)."""
    _entrap._write_replay(scenario, seed, set, str(path))
    return path


class Controller:
    """Base of controllers written in Python.

    Class attributes: `parameters`, the keys of the scenario block
    `controller.<name>` with their defaults (float, int, bool or str; other
    keys are rejected); `sensing_range` (metres: neighbours closer than this
    appear in the observation); `count_radius` (metres, 0: targets' nearby
    counts not needed). The instance is made once per scenario as
    cls(params, scene) with the block's values and a dict of the scene
    (v_limit, a_max, arena, agents, targets).

    `commands(obs)` is called once per step with every agent: obs has
    ids (n,), positions and velocities (n, 2), committed (n,), neighbours in
    flat form (agent i's are rows nb_start[i]:nb_start[i+1] of nb_ids,
    nb_positions, nb_velocities, nb_committed), target_positions and
    target_velocities (t, 2), target_committed, target_nearby and
    target_priority (t,), arena (width, height) and v_limit. It returns
    (velocities (n, 2), targets (n,)): desired velocities in m/step (the
    simulator clips them at v_limit and a_max) and committed target indices
    (-1 for none). Rows are agents in the order of obs.ids.
    """

    parameters = {}
    sensing_range = 0.0
    count_radius = 0.0

    def __init__(self, params, scene):
        self.params = dict(params)
        self.scene = dict(scene)

    def commands(self, obs):  # pragma: no cover - to be overridden
        raise NotImplementedError("a Controller must define commands(obs)")


def register_controller(name, summary="a controller written in Python"):
    """Class decorator: registers a Controller subclass under `name`, so that
    scenario files, load(), run() and compare() can name it in
    controller.name."""

    def register(cls):
        _entrap._register(name, cls, summary)
        return cls

    return register


def neighbours_of(obs, i):
    """Rows of agent i's neighbours in the flat arrays of `obs`."""
    return slice(int(obs.nb_start[i]), int(obs.nb_start[i + 1]))


from .commands import entrap_program, sweep, tune  # noqa: E402
from .env import ParallelEnv, VectorEnv  # noqa: E402
from .data import Table, has_pandas, read_compare, read_run, read_sweep, read_table, read_tune  # noqa: E402

__all__ += ["ParallelEnv", "VectorEnv", "CompareResult", "RunResult", "Table", "entrap_program", "has_pandas", "neighbours_of", "read_compare", "read_run",
            "read_sweep", "read_table", "read_tune", "report", "sweep", "tune", "write_replay"]
