"""The Python module against the entrap command, and controllers in Python."""

import csv
import json
import math
import os

import numpy as np
import pytest

import entrap
from entrap.env import ParallelEnv

OPEN = {
    "arena": {"width": 200, "height": 200},
    "agents": {"positions": [[50, 50], [50, 80], [80, 50]], "a_max": 1},
    "targets": {"positions": [[150, 150]], "motion": "stationary"},
    "steps": 20,
}


def read_trace(path, agents):
    rows = list(csv.DictReader(open(path)))
    steps = max(int(r["step"]) for r in rows) + 1
    pos = np.zeros((steps, agents, 2))
    for r in rows:
        if r["kind"] == "agent":
            pos[int(r["step"]), int(r["id"])] = (float(r["x"]), float(r["y"]))
    return pos


def test_state_and_metrics_equal_the_cli_run(cli, tmp_path):
    out = tmp_path / "run"
    cli("run", "scene1-obstacles", "--seed", "3", "--steps", "300", "--no-render", "-q", "--out", str(out))
    r = entrap.run("scene1-obstacles", seed=3, set={"steps": 300}, trace=True)
    # Positions bit for bit (the trace is written in shortest round-trip form).
    assert np.array_equal(r.trace["positions"], read_trace(out / "trace.csv", 12))
    assert r.metrics == json.load(open(out / "metrics.json"))
    assert format(r.hash, "016x") == json.load(open(out / "run.json"))["final_state_hash"]
    # Stepping by hand gives the same state and indicators.
    sim = entrap.load("scene1-obstacles", seed=3, set={"steps": 300})
    sim.step(150)
    sim.step(150)
    assert sim.hash == r.hash
    assert sim.metrics() == r.metrics
    assert np.array_equal(sim.state["positions"], r.trace["positions"][-1])


def test_state_arrays_are_copies_in_id_order():
    sim = entrap.load("scene2-passages", seed=2, set={"agents.count": 100, "agents.region": {"min": [5, 5], "max": [245, 245]}})
    before = sim.state
    p = before["positions"].copy()
    sim.step(5)
    assert np.array_equal(before["positions"], p)  # the copy did not move
    assert sim.state["positions"].shape == (100, 2)
    assert sim.state["committed"].dtype.kind == "i"


def test_compare_equals_the_cli(cli, tmp_path):
    out = tmp_path / "cmp"
    cli("compare", "paper-two-targets", "--seeds", "4", "--steps", "200", "--set", "grn:agents.a_max=8", "-q", "--no-replay", "--out", str(out))
    py = entrap.compare("paper-two-targets", ["agent", "grn"], seeds=4, set={"steps": 200, "grn:agents.a_max": 8})
    rows = {(r["indicator"], r["controller"]): r for r in csv.DictReader(open(out / "aggregate.csv"))}
    for key, per in py["aggregate"].items():
        for ctl, a in per.items():
            row = rows[(key, ctl)]
            assert int(row["runs_with_value"]) == a["runs_with_value"]
            if a["runs_with_value"]:
                assert float(row["mean"]) == a["mean"], key


def test_bad_input_is_one_clear_error():
    with pytest.raises(entrap.ScenarioError, match=r"agents.cuont: unknown key; did you mean 'count'\?"):
        entrap.load(set={"agents.cuont": 3})
    with pytest.raises(entrap.ScenarioError, match="no such file or built-in scenario"):
        entrap.load("no-such-scene")


@entrap.register_controller("test-constant", "wants the same velocity for every agent")
class Constant(entrap.Controller):
    parameters = {"vx": 10.0, "vy": 0.0}

    def commands(self, obs):
        v = np.tile([self.params["vx"], self.params["vy"]], (len(obs.ids), 1))
        return v, np.full(len(obs.ids), -1)


def test_python_controller_matches_a_hand_computed_run():
    # v_limit 4, a_max 1: the speed ramps 1, 2, 3, 4, 4 ... m/step in x.
    sim = entrap.load({**OPEN, "controller": {"name": "test-constant"}})
    sim.step(6)
    x = sim.state["positions"][:, 0]
    assert np.array_equal(x, np.array([50, 50, 80]) + (1 + 2 + 3 + 4 + 4 + 4))
    assert np.array_equal(sim.state["velocities"][0], [4.0, 0.0])


def test_python_controller_equals_the_same_rule_in_cpp():
    # The C++ "external" controller with the same constant actions.
    py = entrap.load({**OPEN, "controller": {"name": "test-constant", "test-constant": {"vx": 0.7, "vy": -0.4}}})
    cpp = entrap.load({**OPEN, "controller": {"name": "external"}})
    for _ in range(15):
        cpp.set_actions(np.tile([0.7, -0.4], (3, 1)))
        cpp.step()
        py.step()
        assert np.array_equal(py.state["positions"], cpp.state["positions"])


def test_python_controller_parameters_are_checked():
    with pytest.raises(entrap.ScenarioError, match=r"controller.test-constant.vz: unknown key; did you mean 'vx'\?"):
        entrap.load({**OPEN, "controller": {"name": "test-constant", "test-constant": {"vz": 1}}})
    with pytest.raises(ValueError, match="already registered"):
        entrap.register_controller("agent")(Constant)


@entrap.register_controller("test-boom")
class Boom(entrap.Controller):
    def commands(self, obs):
        if obs.positions[0, 0] > 52:
            raise ZeroDivisionError("the controller divided by zero")
        return np.tile([1.0, 0.0], (len(obs.ids), 1)), np.zeros(len(obs.ids), dtype=int)


@entrap.register_controller("test-shape")
class BadShape(entrap.Controller):
    def commands(self, obs):
        return np.zeros((len(obs.ids), 3)), np.zeros(len(obs.ids))


def test_errors_in_python_controllers_name_the_controller_and_the_step():
    sim = entrap.load({**OPEN, "controller": {"name": "test-boom"}})
    with pytest.raises(RuntimeError, match=r"^step 3: controller 'test-boom': ZeroDivisionError: the controller divided by zero \(at .*test_entrap.py\(\d+\): commands\)$"):
        sim.step(10)
    with pytest.raises(RuntimeError, match=r"controller 'test-shape': commands\(\) must return velocities of shape \(3, 2\)"):
        entrap.load({**OPEN, "controller": {"name": "test-shape"}}).step()
    with pytest.raises(ValueError, match=r"seed 1: step 3: controller 'test-boom'"):
        entrap.compare(OPEN, ["test-boom"], seeds=2)


@entrap.register_controller("test-nearest")
class Nearest(entrap.Controller):
    """Each agent heads for its nearest target and keeps off its neighbours."""
    parameters = {"spacing": 12.0}
    sensing_range = 12.0

    def commands(self, obs):
        d = obs.target_positions[None, :, :] - obs.positions[:, None, :]
        nearest = np.argmin((d ** 2).sum(axis=2), axis=1)
        to = d[np.arange(len(obs.ids)), nearest]
        v = to / np.maximum(np.linalg.norm(to, axis=1, keepdims=True), 1e-9) * obs.v_limit
        for i in range(len(obs.ids)):
            rows = entrap.neighbours_of(obs, i)
            away = obs.positions[i] - obs.nb_positions[rows]
            v[i] += (away / np.maximum(np.linalg.norm(away, axis=1, keepdims=True), 1e-9)).sum(axis=0)
        return v, obs.target_ids[nearest]


def test_python_controller_races_agent_and_grn_on_the_same_targets():
    table = entrap.compare("paper-two-targets", ["test-nearest", "agent", "grn"], seeds=3,
                           set={"steps": 200, "grn:agents.a_max": 8})
    assert table["controllers"] == ["test-nearest", "agent", "grn"]
    occ = table["aggregate"]["mean_sector_occupancy"]
    assert set(occ) == {"test-nearest", "agent", "grn"}
    assert all(0 <= occ[c]["mean"] <= 1 for c in occ)
    assert "test-nearest vs agent" in table["tests"]["mean_sector_occupancy"]


def test_env_follows_the_parallel_api_and_reset_reproduces():
    env = ParallelEnv("paper-two-targets", set={"steps": 50})
    rng = np.random.default_rng(0)
    actions = [{a: rng.uniform(-4, 4, 2) for a in env.possible_agents} for _ in range(50)]

    def episode(seed):
        obs, infos = env.reset(seed=seed)
        assert set(obs) == set(env.possible_agents) and obs["agent_0"].shape == (6,)
        trail = []
        for k in range(60):
            if not env.agents:
                break
            obs, rew, term, trunc, info = env.step(actions[k])
            trail.append((obs["agent_3"].copy(), rew["agent_3"], term["agent_3"], trunc["agent_3"]))
        return trail

    a, b, c = episode(4), episode(4), episode(5)
    assert len(a) == 50 and a[-1][3]  # truncated at the step limit
    assert all(np.array_equal(x[0], y[0]) and x[1:] == y[1:] for x, y in zip(a, b))
    assert not all(np.array_equal(x[0], y[0]) for x, y in zip(a, c))
    assert all(-10 < r[1] <= 1 for r in a)


@entrap.register_controller("test-unmakeable")
class Unmakeable(entrap.Controller):
    def __init__(self, params, scene):
        raise ValueError("no good")


def test_a_controller_that_cannot_be_made_is_a_scenario_error():
    with pytest.raises(entrap.ScenarioError, match=r"^builtin:paper-two-targets: controller.test-unmakeable: the controller could not be made: "
                                                   r"ValueError: no good \(at .*test_entrap.py\(\d+\): __init__\)$"):
        entrap.load(set={"controller.name": "test-unmakeable"})


def test_python_controller_under_local_information_sees_known_targets_and_answers_ids():
    # Each agent knows only the target beside it: one agent per call, its own
    # rows, and the row's id (not its number) as the commitment.
    seen = []

    @entrap.register_controller("test-local")
    class Local(entrap.Controller):
        sensing_range = 12.0

        def commands(self, obs):
            n = len(obs.ids)
            seen.append((n, obs.target_ids.tolist()))
            if len(obs.target_ids) == 0:
                return np.zeros((n, 2)), -np.ones(n, dtype=np.int64)
            d = obs.target_positions[None, :, :] - obs.positions[:, None, :]
            nearest = np.argmin((d ** 2).sum(axis=2), axis=1)
            return np.zeros((n, 2)), obs.target_ids[nearest]

    sim = entrap.load({"arena": {"width": 250, "height": 250},
                       "agents": {"positions": [[20, 20], [200, 200]]},
                       "targets": {"positions": [[40, 40], [220, 220]], "motion": "stationary"},
                       "sensing": {"target_range": 40},
                       "controller": {"name": "test-local"}}, seed=1)
    sim.step(5)
    assert seen and all(n == 1 for n, _ in seen)
    assert [0] in [ids for _, ids in seen] and [1] in [ids for _, ids in seen]
    assert list(sim.state["committed"]) == [0, 1]


def test_odd_arguments_are_one_clear_error_naming_the_argument(tmp_path):
    # Issue 38: the same rules as the command line.
    with pytest.raises(ValueError, match="seeds: must be a whole number of at least 1, got 0"):
        entrap.compare(seeds=0)
    with pytest.raises(ValueError, match="controllers: names 'agent' twice"):
        entrap.compare(controllers=("agent", "agent"), seeds=1)
    with pytest.raises(ValueError, match="first_seed: must be zero or more"):
        entrap.compare(seeds=1, first_seed=-1)
    sim = entrap.load(OPEN)
    with pytest.raises(ValueError, match="n: the number of steps must be zero or more, got -1"):
        sim.step(-1)
    assert sim.step_count == 0
    with pytest.raises(ValueError, match="is a folder, not a scenario file"):
        entrap.load(str(tmp_path))
    bad = tmp_path / "q.yaml"
    bad.write_text('name: "abc\nsteps: 10\n')
    with pytest.raises(ValueError, match="q.yaml:1:7: the quoted value opened here does not end on this line"):
        entrap.load(str(bad))


def test_env_handles_non_finite_actions_and_refuses_to_step_past_its_end():
    env = ParallelEnv(OPEN, max_steps=3)
    env.reset(seed=1)
    actions = {a: np.array([1.0, 0.0]) for a in env.agents}
    actions["agent_1"] = np.array([np.nan, 1.0])
    with pytest.warns(RuntimeWarning, match="actions of agent_1 are not finite; replaced by zero"):
        env.step(actions)
    assert env.numeric_warnings == 1
    with pytest.raises(ValueError, match="unknown agent 'agent_9'"):
        env.step({"agent_9": (0.0, 0.0)})
    env.step({})
    _, _, _, truncations, _ = env.step({})
    assert all(truncations.values()) and env.agents == []
    with pytest.raises(RuntimeError, match="the episode has ended"):
        env.step({})
    env.reset(seed=1)
    env.step({})  # a reset starts another


def test_load_model_reads_the_network_the_simulator_runs(tmp_path):
    # A network without hidden layers whose weights are Eq. 10's a x
    # count_radius and b x 8 scores a r + b N (docs/reference/agent.md).
    linear = tmp_path / "linear.yaml"
    linear.write_text("controller:\n  agent:\n    decision:\n      model: mlp\n"
                      "      mlp: {factors: [distance, count], weights: [32, 160, 0]}\n")
    m = entrap.load_model(linear)
    assert m.factors == ["distance", "count"] and m.hidden == [] and m.count_radius == 32.0
    assert [w.shape for w, _ in m.layers] == [(1, 2)]
    assert m.score(m.inputs(distance=40.0, count=3)) == pytest.approx(40.0 + 20 * 3)
    # One hidden layer: the layers' shapes and a forward pass by hand.
    w = [0.1 * k - 0.7 for k in range(3 * 2 + 2 + 2 + 1)]
    hidden = tmp_path / "hidden.yaml"
    hidden.write_text("controller:\n  agent:\n    decision:\n      model: mlp\n"
                      "      mlp: {factors: [own, count], hidden: [2], weights: %s}\n" % json.dumps(w[:9]))
    m = entrap.load_model(hidden)
    assert [(a.shape, b.shape) for a, b in m.layers] == [((2, 2), (2,)), ((1, 2), (1,))]
    x = m.inputs(count=4, own=1)
    assert list(x) == [1.0, 0.5]
    h = np.maximum(np.array(w[0:4]).reshape(2, 2) @ x + w[4:6], 0)
    assert m.score(x) == pytest.approx(float(np.dot(w[6:8], h) + w[8]))
    assert m.score(np.stack([x, x])).shape == (2,)
    assert "2 -> 2 -> 1" in repr(m)
    # The shipped model loads, and what is not a network is one clear error.
    source = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    shipped = entrap.load_model(os.path.join(source, "scenarios", "models", "agent-mlp.yaml"))
    assert shipped.weights.size == sum(a.size + b.size for a, b in shipped.layers)
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller:\n  agent:\n    decision:\n      model: mlp\n      mlp: {factors: [distance], weights: [1, .nan]}\n")
    with pytest.raises(entrap.ScenarioError, match=r"bad.yaml:5:.*weights\[1\]"):
        entrap.load_model(bad)
    plain = tmp_path / "plain.yaml"
    plain.write_text("controller: {agent: {v_f: 1.0}}\n")
    with pytest.raises(ValueError, match="sets no learned decision"):
        entrap.load_model(plain)
