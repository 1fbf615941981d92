"""`RCSSParallelEnv`: the PettingZoo `ParallelEnv` of one game on the real RoboCup 2D server.

| property          | value                                                                   |
|-------------------|-------------------------------------------------------------------------|
| agents            | `home_0 .. home_{n-1}` (the left team, unums 1..n), `away_0 ..` (right)  |
| action space      | `hybrid`: `Box(-1, 1, (11,))`, the paper's Table 1 shape; `simple`:     |
|                   | `Box(-1, 1, (2,))` = football_env's `[move, rotate]` (`rcss_bridge.actions`) |
| observation space | football_env's `Dict` (`football_env.observation`), from what each      |
|                   | player sees and its own pose estimate (`rcss_bridge.observe`)           |
| reward            | football_env's: goal ±1, plus 0.1 · ball velocity towards the opponents' |
|                   | goal and 0.05 · own velocity towards the ball while shaping is on       |
| episode           | `episode_length` server cycles (400), then every agent is truncated;    |
|                   | goals restart play from a kick-off (`rcss_bridge.episode`)              |
| server            | one rcssserver of its own, started by the first `reset`, stopped by     |
|                   | `close` (`RcssBinaryNotFound` when there is none)                       |

    env = RCSSParallelEnv(RcssEnvConfig(params=EnvParams.for_team_size(2), action_mode="simple"))
    obs, infos = env.reset(seed=0)
    while env.agents:
        obs, rewards, terms, truncs, infos = env.step(
            {agent: env.action_space(agent).sample() for agent in env.agents})
    env.close()

Infos per agent: `score` (own, opponent), `goals` scored this step by (own, opponent),
`missed_cycles` (server cycles some client missed in this step), at the end `outcome` (win 1,
draw 0.5, loss 0), and `server_error` on a step the server broke off (then every agent is
truncated, a warning is logged and the next `reset` restarts the server). The critic's global
state is `global_state(team)` (a dict as football_env's `observe` gives, for the current
step) and, flattened for the home team, PettingZoo's `state()`. The server's random seed
cannot be set, so `reset(seed)` fixes only the kick-off placements.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from football_env.observation import (
    OBS_KEYS,
    GlobalState,
    Observation,
    observation_space,
    player_observation,
)
from football_env.params import AWAY, HOME, TEAM_NAMES, EnvParams
from rcss_bridge.actions import action_space
from rcss_bridge.config import RcssEnvConfig
from rcss_bridge.game import GameStep, RcssGame

AgentID = str
SCORE, GOALS, OUTCOME = "score", "goals", "outcome"  # football_env's info keys
MISSED_CYCLES = "missed_cycles"
SERVER_ERROR = "server_error"


class RCSSParallelEnv(ParallelEnv[AgentID, Observation, np.ndarray]):
    metadata: ClassVar[dict[str, Any]] = {"name": "rcss_football_v0", "render_modes": []}

    def __init__(self, config: RcssEnvConfig | None = None, *, team_size: int | None = None):
        if config is None:
            params = EnvParams() if team_size is None else EnvParams.for_team_size(team_size)
            config = RcssEnvConfig(params=params)
        elif team_size is not None:
            raise ValueError("give either config or team_size, not both")
        self.config = config
        self.game = RcssGame(config)
        self.render_mode = None
        n_home, n_away = config.params.team_sizes
        self.possible_agents = [f"{TEAM_NAMES[HOME]}_{i}" for i in range(n_home)] + [
            f"{TEAM_NAMES[AWAY]}_{i}" for i in range(n_away)
        ]
        self._team_agents = (self.possible_agents[:n_home], self.possible_agents[n_home:])
        self._obs_spaces = {
            agent: observation_space(config.params, team)
            for team, agents in enumerate(self._team_agents)
            for agent in agents
        }
        self._action_space = action_space(config.action_mode)
        self._seeds = np.random.default_rng()
        self.agents: list[AgentID] = []
        self._last: GameStep | None = None

    @property
    def params(self) -> EnvParams:
        return self.game.params

    def observation_space(self, agent: AgentID) -> spaces.Space:
        return self._obs_spaces[agent]

    def action_space(self, agent: AgentID) -> spaces.Space:
        return self._action_space

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[AgentID, Observation], dict[AgentID, dict[str, Any]]]:
        if seed is not None:
            self._seeds = np.random.default_rng(seed)
        self._last = self.game.reset(self._seeds)
        self.agents = list(self.possible_agents)
        return self._split(self._last), self._infos(self._last)

    def step(
        self, actions: dict[AgentID, np.ndarray]
    ) -> tuple[
        dict[AgentID, Observation],
        dict[AgentID, float],
        dict[AgentID, bool],
        dict[AgentID, bool],
        dict[AgentID, dict[str, Any]],
    ]:
        if not self.agents:
            raise RuntimeError("step() called before reset() or after the episode ended")
        missing = [agent for agent in self.agents if agent not in actions]
        unknown = [agent for agent in actions if agent not in self._obs_spaces]
        if missing or unknown:
            raise ValueError(
                f"actions must name every live agent: missing {missing}, unknown {unknown}"
            )
        size = self._action_space.shape[0]
        stacked = np.zeros((len(self.possible_agents), size))
        for i, agent in enumerate(self.possible_agents):
            action = np.asarray(actions[agent], dtype=np.float64)
            if action.shape != (size,):
                raise ValueError(f"action of {agent} must have shape ({size},), got {action.shape}")
            stacked[i] = action
        out = self.game.step(stacked, self._seeds)
        self._last = out
        agents = self.agents
        rewards = dict(zip(agents, out.reward.tolist(), strict=True))
        terminations = dict.fromkeys(agents, False)
        truncations = dict.fromkeys(agents, out.done)
        obs, infos = self._split(out), self._infos(out)
        if out.done:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def global_state(self, team: int) -> GlobalState:
        """`team`'s critic state now: `ball [5]`, `team [N, 10]`, `opponents [N_opp, 10]`."""
        if self._last is None:
            raise RuntimeError("global_state() called before reset()")
        return self._last.global_state[team]

    def state(self) -> np.ndarray:
        """The home team's global state, flattened (PettingZoo's optional `state()`)."""
        return np.concatenate([value.ravel() for value in self.global_state(HOME).values()])

    def set_shaping(self, enabled: bool) -> None:
        """Switch the shaped reward terms (and with `set_pieces="auto"` the set pieces)."""
        self.game.set_shaping(enabled)

    def render(self) -> None:
        return None

    def close(self) -> None:
        self.game.close()
        self.agents = []

    def _split(self, out: GameStep) -> dict[AgentID, Observation]:
        """Per-agent observation dicts from each team's `[N_team, ...]` arrays."""
        result: dict[AgentID, Observation] = {}
        for agents, obs in zip(self._team_agents, out.obs, strict=True):
            for i, agent in enumerate(agents):
                result[agent] = player_observation(*(obs[key][i] for key in OBS_KEYS))
        return result

    def _infos(self, out: GameStep) -> dict[AgentID, dict[str, Any]]:
        home, away = out.score.tolist()
        home_goals, away_goals = out.goals.tolist()
        per_team: list[dict[str, Any]] = [
            {SCORE: (home, away), GOALS: (home_goals, away_goals)},
            {SCORE: (away, home), GOALS: (away_goals, home_goals)},
        ]
        for team in per_team:
            team[MISSED_CYCLES] = out.missed_cycles
            if out.failed is not None:
                team[SERVER_ERROR] = out.failed
        if out.done:
            per_team[HOME][OUTCOME] = 0.5 + 0.5 * float(np.sign(home - away))
            per_team[AWAY][OUTCOME] = 1.0 - per_team[HOME][OUTCOME]
        return {
            agent: per_team[team].copy()
            for team, agents in enumerate(self._team_agents)
            for agent in agents
        }
