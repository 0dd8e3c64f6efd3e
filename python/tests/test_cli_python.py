"""Controllers written in Python, named in scenario files and run by the
entrap command itself (its embedded interpreter): run, compare against
AGENT, tune their parameters, and one line for every bad input."""

import filecmp
import json
import subprocess

import pytest

import entrap

RING = '''
import numpy as np


class Ring:
    parameters = {"spacing": 16.0, "gain": 0.5}

    def __init__(self, params, scene):
        self.spacing, self.gain, self.v_limit = params["spacing"], params["gain"], scene["v_limit"]
        self.sensing_range = 20.0

    def commands(self, obs):
        p, t = obs.positions, obs.target_positions
        d = t[None, :, :] - p[:, None, :]
        k = np.argmin((d ** 2).sum(axis=2), axis=1)
        off = d[np.arange(len(p)), k]
        r = np.linalg.norm(off, axis=1, keepdims=True) + 1e-9
        v = off / r * np.clip(r - self.spacing, -self.v_limit, self.v_limit) * self.gain
        return v, k
'''

SCENE = "name: ring-python\nsteps: 150\ncontroller:\n  name: python\n  python: {module: ring, class: Ring, spacing: 14}\n"


@pytest.fixture
def ring(tmp_path):
    (tmp_path / "ring.py").write_text(RING)
    (tmp_path / "ring.yaml").write_text(SCENE)
    return tmp_path


def entrap_cli(entrap_bin, cwd, *args):
    return subprocess.run([entrap_bin, *args], capture_output=True, text=True, cwd=cwd)


def test_the_command_runs_a_python_controller_as_the_module_does(entrap_bin, ring):
    a = entrap_cli(entrap_bin, ring, "run", "ring.yaml", "--seed", "3", "--no-render", "-q", "--out", "a")
    assert a.returncode == 0, a.stderr
    b = entrap_cli(entrap_bin, ring, "run", "ring.yaml", "--seed", "3", "--no-render", "-q", "--out", "b")
    assert filecmp.cmp(ring / "a" / "trace.csv", ring / "b" / "trace.csv", shallow=False)
    # The same class registered in Python gives the same run, bit for bit.
    import importlib.util
    spec = importlib.util.spec_from_file_location("ring_for_module", ring / "ring.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    try:
        entrap.register_controller("ring_cli_twin")(mod.Ring)
    except ValueError:
        pass  # (registered by an earlier run of this test in the same session)
    r = entrap.run({"name": "ring-python", "steps": 150, "controller": {"name": "ring_cli_twin", "ring_cli_twin": {"spacing": 14}}}, seed=3)
    assert r.metrics == json.load(open(ring / "a" / "metrics.json"))
    # And the scenario file itself, from Python (controller.name: python there too).
    same = entrap.run(str(ring / "ring.yaml"), seed=3, set={"controller.python.path": str(ring)})
    assert same.metrics == r.metrics


def test_compare_races_it_against_agent_and_tune_tunes_it(entrap_bin, ring):
    c = entrap_cli(entrap_bin, ring, "compare", "ring.yaml", "--controllers", "python,agent", "--seeds", "3", "--no-replay", "-q",
                   "--out", "cmp")
    assert c.returncode == 0, c.stderr
    runs = entrap.read_compare(ring / "cmp").runs
    assert sorted(set(runs["controller"])) == ["agent", "python"]
    t = entrap_cli(entrap_bin, ring, "tune", "ring.yaml", "--param", "controller.python.spacing=8:24", "--minimize",
                   "mean(first_step_all_targets_entrapped_at_once)", "--seeds", "2", "--budget", "16", "--holdout", "2", "-q", "--out",
                   "tuned")
    assert t.returncode == 0, t.stderr
    assert "spacing" in (ring / "tuned" / "best.yaml").read_text()


@pytest.mark.parametrize("setting,message", [
    ("controller.python.module=nosuch", "controller.python.module: cannot import 'nosuch'"),
    ("controller.python.class=Nope", "controller.python.class: module 'ring' has no 'Nope'"),
    ("controller.python.spacin=3", "controller.python.spacin: unknown key; did you mean 'spacing'?"),
    ("controller.python.spacing=abc", "controller.python.spacing: expected a finite number"),
    ("controller.python={class: Ring}", "controller.python.module: name the Python module"),
])
def test_bad_python_controllers_get_one_line(entrap_bin, ring, setting, message):
    r = entrap_cli(entrap_bin, ring, "run", "ring.yaml", "--set", setting, "-q", "--out", "bad")
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (ring / "bad").exists()
