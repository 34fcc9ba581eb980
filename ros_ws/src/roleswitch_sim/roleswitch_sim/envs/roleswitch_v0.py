"""The paper's scenario as a PettingZoo environment: `env` (AEC), `parallel_env`, `raw_env`.

    from roleswitch_sim.envs import roleswitch_v0
    env = roleswitch_v0.parallel_env(map="map3", robots=6, seed=1)
    obs, infos = env.reset()
    while env.agents:
        actions = {a: policy(obs[a]) for a in env.agents if infos[a]["due"]}
        obs, rewards, terminations, truncations, infos = env.step(actions)

Agents are "robot_1".."robot_N" (the node graph's robot1..robotN); an action is a role (0 FORAGER, 1 SOLDIER, 2 MECHANIC).
A robot is asked for a role only when the paper's QLEARN would consult its learner; its
info then says `due: True`, why (`reason`), and how many iterations passed since its
last decision (`duration`, the semi-MDP's time); its reward is what it earned over them.
Between decisions the engine runs compiled. The parallel env returns every agent's
observation at each step and reads only the due agents' actions (a due agent without an
action is an error); the AEC env hands the turn to the due agents only, in order.
A dead robot stays an agent: STOPped, never due, `alive: False` (its "state" observation
the last it had, its "percept" all zero: it perceives nothing), until a mechanic repairs
it; it is then due with reason "start". Clearing the field
or every robot dead ends the episode (termination); the iteration cap is a truncation.
`reset(seed=s)` starts trial 0 of world 0 of seed s; a `reset()` without a seed starts
the next trial of the same world (episode t + 1), so a learner trains over trials as
the paper's robots do.
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import wrappers

from roleswitch_robot.core.params import DEFAULT_REWARD_FN
from roleswitch_robot.core.percept import N_PERCEPT
from roleswitch_robot.core.roles import N_ROLES
from roleswitch_robot.core.states import bits_of_state, role_of_state, triggers_of_bits

from ..world.state import MAX_ITERATIONS
from ..world.world_layout import END_CAP
from .batched import REASONS, RoleSwitchBatch

OBSERVATIONS = ("state", "percept")
METADATA = {"name": "roleswitch_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}


class _Core:
    """What both APIs share: arguments, spaces, the one-world batch, observations, infos."""

    def __init__(self, map: str = "map3", robots: int | None = None, team: int | None = None, seed: int = 0,
                 max_iterations: int = MAX_ITERATIONS, reward: str = DEFAULT_REWARD_FN,
                 observation: str = "state", sensor: str = "all_round", render_mode: str | None = None) -> None:
        if robots is not None and team is not None:
            raise ValueError(f"give robots or team (the team size), not both: robots={robots!r}, team={team!r}")
        if observation not in OBSERVATIONS:
            raise ValueError(f"unknown observation {observation!r}; expected one of {', '.join(OBSERVATIONS)}")
        if render_mode not in (None, *METADATA["render_modes"]):
            raise ValueError(f"unknown render_mode {render_mode!r}; expected None or 'rgb_array'")
        self._kw = {"map": map, "robots": robots if robots is not None else team, "max_iterations": max_iterations,
                    "reward": reward, "sensor": sensor}
        self._seed, self.observation_kind, self.render_mode = seed, observation, render_mode
        self.batch = RoleSwitchBatch(seed=seed, **self._kw)     # checks the arguments now
        self.possible_agents = [f"robot_{i + 1}" for i in range(self.batch.N)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        if observation == "state":      # detect_enemy, is_invasion, detect_dead, is_dieoff, the held role
            self._observation_spaces = {a: spaces.MultiDiscrete([2, 2, 2, 2, N_ROLES], dtype=np.int64)
                                        for a in self.possible_agents}
        else:                           # the percept row (roleswitch_robot.core.percept)
            self._observation_spaces = {a: spaces.Box(-np.inf, np.inf, (N_PERCEPT,), np.float64)
                                        for a in self.possible_agents}
        self._action_spaces = {a: spaces.Discrete(N_ROLES) for a in self.possible_agents}
        self._fresh = True

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_spaces[agent]

    def _start(self, seed: int | None) -> None:
        if seed is not None or self._fresh:
            self.batch = RoleSwitchBatch(seed=self._seed if seed is None else int(seed), **self._kw)
        self._fresh = False
        self.d = self.batch.reset()

    def _obs(self, i: int) -> np.ndarray:
        if self.observation_kind == "percept":
            return self.batch.percept()[0, i]
        s = int(self.d.state[0, i])
        return np.array([*triggers_of_bits(bits_of_state(s)), role_of_state(s)], dtype=np.int64)

    def _info(self, i: int) -> dict:
        d = self.d
        due = bool(d.due[0, i])
        return {"due": due, "reason": REASONS[int(d.reason[0, i])] if due else None,
                "duration": int(d.duration[0, i]), "alive": bool(d.alive[0, i]),
                "state_index": int(d.state[0, i]), "iteration": int(d.iteration[0]), "trial": int(self.batch.trial[0])}

    def _ended(self) -> tuple[bool, bool]:
        """(terminated, truncated) of the episode."""
        if not self.d.done[0]:
            return False, False
        return (False, True) if int(self.d.end[0]) == END_CAP else (True, False)

    def _advance(self, roles: dict[int, int]) -> None:
        full = np.zeros((1, self.batch.N), np.int64)
        for i, a in roles.items():
            if not self.action_space(self.possible_agents[i]).contains(a):
                raise ValueError(f"{self.possible_agents[i]}: action {a!r} outside the roles 0..{N_ROLES - 1}")
            full[0, i] = int(a)
        self.d = self.batch.step(full)

    def render(self):
        if self.render_mode is None:
            return None
        from ..world.picture import world_rgb
        return world_rgb(self.batch.worlds, 0)

    def close(self) -> None:
        pass


class parallel_env(_Core, ParallelEnv):
    """All agents observe at every step; the due ones act (module doc)."""
    metadata = METADATA

    def __init__(self, **kwargs) -> None:
        _Core.__init__(self, **kwargs)
        self.agents: list[str] = []

    def reset(self, seed: int | None = None, options: dict | None = None):
        self._start(seed)
        self.agents = self.possible_agents[:]
        return {a: self._obs(i) for i, a in enumerate(self.agents)}, {a: self._info(i) for i, a in enumerate(self.agents)}

    def step(self, actions: dict):
        if not self.agents:
            raise RuntimeError("step() after the episode ended: reset() first")
        roles = {}
        for i in np.flatnonzero(self.d.due[0]):
            agent = self.possible_agents[i]
            if agent not in actions:
                raise ValueError(f"{agent} is due (info['due']) and has no action")
            roles[int(i)] = actions[agent]
        for agent in actions:
            if agent not in self._index:
                raise ValueError(f"unknown agent {agent!r}; agents are {', '.join(self.possible_agents)}")
        self._advance(roles)
        terminated, truncated = self._ended()
        agents = self.agents
        obs = {a: self._obs(i) for i, a in enumerate(agents)}
        rewards = {a: float(self.d.reward[0, i]) for i, a in enumerate(agents)}
        infos = {a: self._info(i) for i, a in enumerate(agents)}
        terms, truncs = dict.fromkeys(agents, terminated), dict.fromkeys(agents, truncated)
        if terminated or truncated:
            self.agents = []
        return obs, rewards, terms, truncs, infos


class raw_env(_Core, AECEnv):
    """The AEC form: the turn goes to each due agent in turn; when the last of them has
    acted, the engine runs to the next decision (module doc)."""
    metadata = METADATA

    def __init__(self, **kwargs) -> None:
        _Core.__init__(self, **kwargs)
        self.agents: list[str] = []

    def reset(self, seed: int | None = None, options: dict | None = None) -> None:
        self._start(seed)
        self.agents = self.possible_agents[:]
        self.rewards = dict.fromkeys(self.agents, 0.0)
        self._cumulative_rewards = dict.fromkeys(self.agents, 0.0)
        self.terminations = dict.fromkeys(self.agents, False)
        self.truncations = dict.fromkeys(self.agents, False)
        self._roles: dict[int, int] = {}
        self._after_engine()

    def observe(self, agent: str) -> np.ndarray:
        return self._obs(self._index[agent])

    def _after_engine(self) -> None:
        self.infos = {a: self._info(self._index[a]) for a in self.agents}
        self._turns = [self.possible_agents[i] for i in np.flatnonzero(self.d.due[0])]
        terminated, truncated = self._ended()
        if terminated or truncated:
            self.terminations = dict.fromkeys(self.agents, terminated)
            self.truncations = dict.fromkeys(self.agents, truncated)
            self._turns = self.agents[:]
        self.agent_selection = self._turns[0]

    def step(self, action) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        if not self.action_space(agent).contains(action):
            raise ValueError(f"{agent}: action {action!r} outside the roles 0..{N_ROLES - 1}")
        self._cumulative_rewards[agent] = 0.0
        self._roles[self._index[agent]] = int(action)
        self._turns.pop(0)
        if self._turns:
            self._clear_rewards()
            self.agent_selection = self._turns[0]
        else:
            self._advance(self._roles)
            self._roles = {}
            self.rewards = {a: float(self.d.reward[0, self._index[a]]) for a in self.agents}
            self._after_engine()
        self._accumulate_rewards()


def env(**kwargs) -> AECEnv:
    """The AEC environment with PettingZoo's usual checks (order, bounds) wrapped around it."""
    e = raw_env(**kwargs)
    e = wrappers.AssertOutOfBoundsWrapper(e)
    return wrappers.OrderEnforcingWrapper(e)
