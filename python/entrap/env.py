"""A learning environment with the PettingZoo parallel API (no PettingZoo
needed): entrap.env.ParallelEnv.

Each agent of the scenario is a learning agent named "agent_<id>". Its
action is its desired velocity (2 floats, m/step; the simulator clips it at
v_limit and a_max, and every move is swept against walls and obstacles).
Its observation is 6 floats: its position (x, y), its velocity (vx, vy),
and the offset (dx, dy) to its nearest target, all in metres or m/step.
Every agent commits to its nearest target (for the grouping indicators).

Default reward, the same for every agent (a team reward) at every step:
the fraction of all targets' sectors that are occupied (the paper's
sector occupancy, from the indicators: 1 when every target is entrapped),
minus 0.1 for each pair of agents closer than two body radii (a collision).
Termination: every target entrapped at once (all sectors occupied).
Truncation: the scenario's `steps` reached. `reset(seed=...)` makes the
same episode for the same seed.

Spaces are Gymnasium Boxes (gymnasium's own when it is importable, else
entrap.spaces.Box with the same interface), one object per agent kept for
the env's life; reset(seed=s) seeds agent i's spaces with s + i.
`render_mode="rgb_array"` makes render() return the current state drawn by
the cairo renderer, a (height, width, 3) uint8 array.
"""

import warnings

import numpy as np

from . import _entrap
from .spaces import Box


class ParallelEnv:
    """PettingZoo-style parallel environment over an entrap scenario."""

    metadata = {"name": "entrap_parallel_v0", "render_modes": ["rgb_array"], "render_fps": 10, "is_parallelizable": True}

    def __init__(self, scenario="paper-two-targets", set=None, max_steps=None, collision_penalty=0.1, render_mode=None,
                 render_width=600):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: {render_mode!r} is not one of None, 'rgb_array'")
        self.render_mode = render_mode
        self.render_width = int(render_width)
        overrides = dict(set or {})
        overrides["controller.name"] = "external"
        self._scenario = scenario
        self._set = overrides
        self._sim = _entrap.Simulation(scenario, None, overrides, 1)
        self.max_steps = int(max_steps) if max_steps is not None else int(self._sim.steps)
        self.collision_penalty = float(collision_penalty)
        n = len(self._sim.state["positions"])
        self.possible_agents = [f"agent_{i}" for i in range(n)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents = list(self.possible_agents)
        self._v_limit = float(self._sim.scenario["agents"]["v_limit"])
        self._done = False
        self.numeric_warnings = 0
        # One space object per agent, kept: position in the arena, any
        # velocity, an offset within the arena's extent.
        w, h = float(self._sim.scenario["arena"]["width"]), float(self._sim.scenario["arena"]["height"])
        inf = np.inf
        low = np.array([0.0, 0.0, -inf, -inf, -w, -h])
        high = np.array([w, h, inf, inf, w, h])
        self.observation_spaces = {a: Box(low, high, (6,), np.float64) for a in self.possible_agents}
        self.action_spaces = {a: Box(-self._v_limit, self._v_limit, (2,), np.float64) for a in self.possible_agents}

    def _known(self, agent):
        if agent not in self._index:
            raise ValueError(f"unknown agent {agent!r} (agents are agent_0 .. agent_{len(self.possible_agents) - 1})")
        return agent

    def observation_space(self, agent):
        """The agent's observation space (the same object at every call)."""
        return self.observation_spaces[self._known(agent)]

    def action_space(self, agent):
        """The agent's action space: desired velocity, each coordinate within v_limit."""
        return self.action_spaces[self._known(agent)]

    @property
    def unwrapped(self):
        return self

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    def render(self):
        """With render_mode="rgb_array": the current state as a (height,
        width, 3) uint8 image (entrap render's picture); else None."""
        if self.render_mode != "rgb_array":
            warnings.warn("render() without render_mode='rgb_array' draws nothing", UserWarning, stacklevel=2)
            return None
        return self._sim.render_rgb(self.render_width)

    def close(self):
        """Nothing to release (the simulation is freed with the env)."""

    def state(self):
        """The global state: every agent's observation, one after another."""
        return np.concatenate([self._observations()[a] for a in self.possible_agents])

    def _observations(self):
        s = self._sim.state
        p, v, t = s["positions"], s["velocities"], s["targets"]
        d = t[None, :, :] - p[:, None, :]
        nearest = np.argmin((d ** 2).sum(axis=2), axis=1)
        offset = d[np.arange(len(p)), nearest]
        obs = np.concatenate([p, v, offset], axis=1)
        return {a: obs[i].copy() for i, a in enumerate(self.possible_agents)}

    def reset(self, seed=None, options=None):
        """Starts an episode; the same seed gives the same episode."""
        self._sim = _entrap.Simulation(self._scenario, seed, self._set, 1)
        self.agents = list(self.possible_agents)
        self._done = False
        if seed is not None:
            for i, a in enumerate(self.possible_agents):
                self.observation_spaces[a].seed(int(seed) + i)
                self.action_spaces[a].seed(int(seed) + i)
        infos = {a: {} for a in self.agents}
        return self._observations(), infos

    def step(self, actions):
        """actions: {agent: (vx, vy)}; agents left out keep still. Actions
        that are not finite are replaced by zero with a RuntimeWarning, and
        counted in `numeric_warnings` (as `entrap run` counts a controller's
        answers that are not finite). After the episode's end (termination or
        truncation) step raises RuntimeError until reset()."""
        if self._done:
            raise RuntimeError("the episode has ended (every target entrapped, or max_steps reached); call reset() to start another")
        n = len(self.possible_agents)
        a = np.zeros((n, 2))
        bad = []
        for i, name in enumerate(self.possible_agents):
            if name in actions:
                try:
                    a[i] = np.asarray(actions[name], dtype=float).reshape(2)
                except (TypeError, ValueError) as e:
                    raise ValueError(f"actions[{name!r}]: expected 2 numbers (vx, vy), got {actions[name]!r}") from e
                if not np.all(np.isfinite(a[i])):
                    bad.append(name)
                    a[i] = 0.0
        unknown = [k for k in actions if k not in self._index]
        if unknown:
            raise ValueError(f"actions: unknown agent {unknown[0]!r} (agents are agent_0 .. agent_{n - 1})")
        if bad:
            self.numeric_warnings += len(bad)
            warnings.warn(f"actions of {', '.join(bad)} are not finite; replaced by zero (env.numeric_warnings)", RuntimeWarning,
                          stacklevel=2)
        self._sim.set_actions(a)
        self._sim.step(1)
        ind = self._sim.last_indicators()
        sectors = ind["sectors"]
        occupied = np.asarray(ind["occupied"], dtype=float)
        reward = float(occupied.sum() / (sectors * len(occupied))) - self.collision_penalty * ind["collisions"]
        entrapped = bool(np.all(occupied == sectors))
        truncated = self._sim.step_count >= self.max_steps
        obs = self._observations()
        rewards = {a: reward for a in self.agents}
        terminations = {a: entrapped for a in self.agents}
        truncations = {a: truncated and not entrapped for a in self.agents}
        infos = {a: {"step": self._sim.step_count, "occupied": occupied.tolist()} for a in self.agents}
        if entrapped or truncated:
            self.agents = []
            self._done = True
        return obs, rewards, terminations, truncations, infos

    @property
    def simulation(self):
        """The underlying entrap Simulation (state, metrics)."""
        return self._sim


class VectorEnv:
    """B environments of one scenario stepped in one call (entrap's own
    batch: B simulations on C++ threads, the GIL released). Every env is a
    ParallelEnv bit for bit (the same observations, rewards, terminations
    and truncations for the same seed and actions), with arrays instead of
    dicts: observations (B, agents, 6), actions (B, agents, 2), rewards,
    terminations and truncations (B,).

    reset(seed=S) starts env b with seed S + b. An env that ends (every
    target entrapped, or max_steps) is reset within the same step() call,
    its next episode seeded S + b + B * episode: step() returns the new
    episode's first observation for it, and infos["final_observation"]
    (B, agents, 6) holds the ended episode's last one (NaN for envs that
    did not end), with the mask infos["_final_observation"].
    `threads`: OpenMP threads (0: every core this process may use).
    """

    metadata = {"name": "entrap_vector_v0", "autoreset_mode": "same-step"}

    def __init__(self, scenario="paper-two-targets", num_envs=16, set=None, max_steps=None, collision_penalty=0.1, threads=0):
        num_envs = int(num_envs)
        if num_envs < 1:
            raise ValueError(f"num_envs: must be 1 or more, got {num_envs}")
        self.num_envs = num_envs
        self._v = _entrap._VectorSim(scenario, dict(set or {}), num_envs, max_steps, float(collision_penalty), int(threads))
        self._v.reset(0)
        self.max_steps = int(self._v.max_steps)
        n = int(self._v.agents)
        self.num_agents = n
        w, h = self._v.arena
        v_limit = float(self._v.v_limit)
        inf = np.inf
        low = np.tile(np.array([0.0, 0.0, -inf, -inf, -w, -h]), (n, 1))
        high = np.tile(np.array([w, h, inf, inf, w, h]), (n, 1))
        self.single_observation_space = Box(low, high, (n, 6), np.float64)
        self.single_action_space = Box(-v_limit, v_limit, (n, 2), np.float64)
        self.observation_space = Box(np.broadcast_to(low, (num_envs, n, 6)), np.broadcast_to(high, (num_envs, n, 6)), (num_envs, n, 6),
                                     np.float64)
        self.action_space = Box(-v_limit, v_limit, (num_envs, n, 2), np.float64)
        self.numeric_warnings = 0

    def reset(self, seed=None, options=None):
        """Starts every env (env b with seed + b; seed None: 0); returns
        (observations (B, agents, 6), infos)."""
        s = 0 if seed is None else int(seed)
        if s < 0:
            raise ValueError(f"seed: must be zero or more, got {s}")
        self._v.reset(s)
        if seed is not None:
            self.action_space.seed(s)
            self.observation_space.seed(s)
        return self._v.observations(), {"episode_step": self._v.steps()}

    def step(self, actions):
        """actions (B, agents, 2) in m/step; not finite: zero, with a
        RuntimeWarning and counted in numeric_warnings."""
        a = np.asarray(actions, dtype=float)
        expected = (self.num_envs, self.num_agents, 2)
        if a.shape != expected:
            raise ValueError(f"actions: shape {a.shape}, expected {expected}")
        bad = ~np.isfinite(a).all(axis=2)
        if bad.any():
            self.numeric_warnings += int(bad.sum())
            a = np.where(bad[..., None], 0.0, a)
            warnings.warn(f"{int(bad.sum())} actions are not finite; replaced by zero (numeric_warnings)", RuntimeWarning, stacklevel=2)
        obs, rewards, terms, truncs, final = self._v.step(np.ascontiguousarray(a))
        ended = terms | truncs
        infos = {"final_observation": final, "_final_observation": ended, "episode_step": self._v.steps()}
        return obs, rewards, terms, truncs, infos

    def close(self):
        """Nothing to release (the simulations are freed with the env)."""

    @property
    def unwrapped(self):
        return self
