"""The parallel environment against the PettingZoo Parallel API and
Gymnasium's spaces: pettingzoo's own parallel_api_test where pettingzoo is
importable, and in any case the same properties checked here."""

import numpy as np
import pytest

import entrap
from entrap.env import ParallelEnv
from entrap.spaces import Box

SMALL = {"steps": 30}


def test_spaces_are_kept_seeded_and_contain_what_the_env_gives():
    env = ParallelEnv("paper-two-targets", set=SMALL)
    a = env.possible_agents[0]
    assert env.observation_space(a) is env.observation_space(a)
    assert env.action_space(a) is env.action_space(a)
    assert env.unwrapped is env
    obs, infos = env.reset(seed=5)
    assert set(obs) == set(env.agents) == set(infos)
    for agent, o in obs.items():
        assert env.observation_space(agent).contains(o), agent
    # The same seed, the same samples.
    first = [env.action_space(x).sample() for x in env.agents]
    env.reset(seed=5)
    again = [env.action_space(x).sample() for x in env.agents]
    assert all(np.array_equal(p, q) for p, q in zip(first, again))
    for x, s in zip(env.agents, first):
        assert env.action_space(x).contains(s)
    assert not env.action_space(a).contains(np.array([1e9, 0.0]))
    assert not env.action_space(a).contains(np.zeros(3))
    with pytest.raises(ValueError, match="unknown agent"):
        env.observation_space("agent_99")


def test_an_episode_follows_the_parallel_api():
    env = ParallelEnv("paper-two-targets", set=SMALL)
    obs, _ = env.reset(seed=1)
    steps = 0
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        steps += 1
        for d in (obs, rewards, terms, truncs, infos):
            assert set(d) <= set(env.possible_agents)
        assert set(rewards) == set(terms) == set(truncs) == set(infos)
        for agent, o in obs.items():
            assert env.observation_space(agent).contains(o)
    assert steps <= 30 and env.num_agents == 0 and env.max_num_agents == 12
    with pytest.raises(RuntimeError):
        env.step({})
    # Same seed and actions: the same episode.
    def episode(seed):
        e = ParallelEnv("paper-two-targets", set=SMALL)
        e.reset(seed=seed)
        for a in e.possible_agents:
            e.action_space(a).seed(0)
        out = []
        while e.agents:
            o, r, *_ = e.step({a: e.action_space(a).sample() for a in e.agents})
            out.append(np.concatenate([o[a] for a in sorted(o)]))
        return np.array(out)
    assert np.array_equal(episode(3), episode(3))
    assert env.state().shape == (12 * 6,)


def test_rgb_array_rendering_draws_the_state():
    env = ParallelEnv("paper-two-targets", set=SMALL, render_mode="rgb_array", render_width=200)
    env.reset(seed=2)
    image = env.render()
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3 and image.shape[1] == 200
    assert image.std() > 0  # something is drawn
    env.step({a: np.array([1.0, 0.0]) for a in env.agents})
    assert not np.array_equal(env.render(), image)  # the agents moved
    with pytest.raises(ValueError, match="render_mode"):
        ParallelEnv("paper-two-targets", render_mode="human")
    plain = ParallelEnv("paper-two-targets", set=SMALL)
    with pytest.warns(UserWarning):
        assert plain.render() is None


def test_box_without_gymnasium_behaves_as_gymnasiums():
    b = Box(-1.0, 1.0, (2,), np.float64, seed=4)
    s = b.sample()
    assert s.shape == (2,) and b.contains(s) and s in b
    b.seed(4)
    assert np.array_equal(b.sample(), s)
    u = Box(np.array([0.0, -np.inf]), np.array([1.0, np.inf]), (2,))
    assert u.contains(u.sample()) and not u.contains([2.0, 0.0])


def test_pettingzoos_own_parallel_api_test():
    pz = pytest.importorskip("pettingzoo.test")
    pz.parallel_api_test(ParallelEnv("paper-two-targets", set=SMALL), num_cycles=20)


def test_vector_env_is_b_parallel_envs_bit_for_bit():
    from entrap.env import VectorEnv
    B, steps = 5, 25
    vec = VectorEnv("paper-two-targets", num_envs=B, set={"steps": 12}, threads=2)
    obs, _ = vec.reset(seed=40)
    singles = [ParallelEnv("paper-two-targets", set={"steps": 12}) for _ in range(B)]
    episodes = [0] * B
    single_obs = [e.reset(seed=40 + b)[0] for b, e in enumerate(singles)]
    names = singles[0].possible_agents
    for b in range(B):
        assert np.array_equal(obs[b], np.array([single_obs[b][a] for a in names]))
    rng = np.random.default_rng(1)
    ended_somewhere = False
    for k in range(steps):
        actions = rng.uniform(-4, 4, size=(B, len(names), 2))
        obs, rewards, terms, truncs, infos = vec.step(actions)
        for b, e in enumerate(singles):
            o, r, te, tr, _ = e.step({a: actions[b, i] for i, a in enumerate(names)})
            mine = np.array([o[a] for a in names])
            assert rewards[b] == r[names[0]] and terms[b] == te[names[0]] and truncs[b] == tr[names[0]], (k, b)
            if te[names[0]] or tr[names[0]]:
                ended_somewhere = True
                assert infos["_final_observation"][b]
                assert np.array_equal(infos["final_observation"][b], mine)
                episodes[b] += 1
                fresh = e.reset(seed=40 + b + B * episodes[b])[0]
                mine = np.array([fresh[a] for a in names])
            else:
                assert not infos["_final_observation"][b] and np.isnan(infos["final_observation"][b]).all()
            assert np.array_equal(obs[b], mine), (k, b)
    assert ended_somewhere  # 25 steps of 12-step episodes: every env was reset
    assert vec.observation_space.shape == (B, 12, 6) and vec.action_space.contains(vec.action_space.sample())
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((B, 3, 2)))
    with pytest.warns(RuntimeWarning):
        vec.step(np.full((B, 12, 2), np.nan))
    assert vec.numeric_warnings == B * 12
    with pytest.raises(ValueError, match="num_envs"):
        VectorEnv("paper-two-targets", num_envs=0)


def test_vector_env_is_the_same_whatever_the_threads():
    from entrap.env import VectorEnv
    out = []
    for threads in (1, 2):
        v = VectorEnv("paper-two-targets", num_envs=8, set={"steps": 20}, threads=threads)
        v.reset(seed=3)
        rng = np.random.default_rng(9)
        trace = [v.step(rng.uniform(-4, 4, size=(8, 12, 2)))[0] for _ in range(30)]
        out.append(np.array(trace))
    assert np.array_equal(out[0], out[1])
