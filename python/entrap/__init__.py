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

from types import SimpleNamespace

import numpy as np

from ._entrap import ScenarioError, Simulation, __version__, builtin_scenarios, controllers
from . import _entrap

__all__ = ["Controller", "ScenarioError", "Simulation", "builtin_scenarios", "compare", "controllers", "load",
           "register_controller", "run", "__version__"]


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
    return SimpleNamespace(**out)


def compare(scenario="paper-two-targets", controllers=("agent", "grn"), seeds=20, first_seed=1, set=None, threads=0):
    """Every controller on seeds first_seed .. first_seed + seeds - 1 (the
    same targets per seed), as `entrap compare`: a dict with "runs" (one
    summary per run), "aggregate" (per indicator and controller: mean,
    median, 95 % bootstrap interval, runs with a value) and "tests"
    (Mann-Whitney U between controllers). Keys of `set` may name one
    controller ("grn:agents.a_max")."""
    return _entrap._compare(scenario, list(controllers), seeds, first_seed, set, threads)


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


__all__ += ["neighbours_of", "write_replay"]
