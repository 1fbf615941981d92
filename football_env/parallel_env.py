"""`FootballParallelEnv`: the PettingZoo `ParallelEnv` view of one game.

| property           | value                                                                |
|--------------------|----------------------------------------------------------------------|
| agents             | `home_0 .. home_{n-1}`, `away_0 .. away_{m-1}` (shirt order)         |
| action space       | `Box(-1, 1, (2,))`: `[move, rotate]`, positive rotate turns clockwise |
| observation space  | `Dict` of `football_env.observation` (egocentric, own team attacks +x) |
| reward             | goal +1 / conceded -1, plus 0.1 · ball velocity towards the opponents' |
|                    | goal and 0.05 · own velocity towards the ball while shaping is on    |
| episode            | 400 steps, then every agent is truncated; goals restart play only    |
| render modes       | `rgb_array`                                                          |

Infos per agent: `score` (own, opponent), `goals` scored this step by (own, opponent), and at the
end `outcome` (win 1, draw 0.5, loss 0). The adapter is a thin layer over a batch of one game
of the batched core.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from football_env import core
from football_env.observation import (
    OBS_KEYS,
    Observation,
    action_space,
    empty_global_state,
    empty_observation,
    observation_space,
    observe,
    player_observation,
)
from football_env.params import AWAY, HOME, TEAM_NAMES, EnvParams
from football_env.state import EnvState

AgentID = str


class FootballParallelEnv(ParallelEnv[AgentID, Observation, np.ndarray]):
    metadata: ClassVar[dict[str, Any]] = {
        "name": "football_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 20,
    }

    def __init__(
        self,
        params: EnvParams | None = None,
        *,
        team_size: int | None = None,
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        if params is None:
            params = EnvParams() if team_size is None else EnvParams.for_team_size(team_size)
        elif team_size is not None:
            raise ValueError("give either params or team_size, not both")
        self.params = params.replace(**overrides) if overrides else params
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        n_home, n_away = self.params.team_sizes
        self.possible_agents = [f"{TEAM_NAMES[HOME]}_{i}" for i in range(n_home)] + [
            f"{TEAM_NAMES[AWAY]}_{i}" for i in range(n_away)
        ]
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self._team_agents = (self.possible_agents[:n_home], self.possible_agents[n_home:])
        self._obs_spaces = {
            agent: observation_space(self.params, self._team(agent))
            for agent in self.possible_agents
        }
        self._action_space = action_space()
        self._seeds = np.random.default_rng()
        self._actions = np.zeros((1, self.params.num_players, 2))
        # Buffers that never leave the adapter (observations handed out are always fresh).
        self._step_out = core.empty_step_output(1, self.params.num_players)
        self._globals = tuple(empty_global_state(self.params, team, 1) for team in (HOME, AWAY))
        self.agents: list[AgentID] = []
        self.game_state: EnvState | None = None

    def _team(self, agent: AgentID) -> int:
        return HOME if self._index[agent] < self.params.team_sizes[0] else AWAY

    def observation_space(self, agent: AgentID) -> spaces.Space:
        return self._obs_spaces[agent]

    def action_space(self, agent: AgentID) -> spaces.Space:
        return self._action_space

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[AgentID, Observation], dict[AgentID, dict[str, Any]]]:
        if seed is not None:
            self._seeds = np.random.default_rng(seed)
        game_seed = int(self._seeds.integers(2**63))
        self.game_state = core.reset(self.params, 1, game_seed)
        self.agents = list(self.possible_agents)
        no_goals = np.zeros(2, dtype=np.int64)
        return self._observations(), self._infos(no_goals, done=False)

    def step(
        self, actions: dict[AgentID, np.ndarray]
    ) -> tuple[
        dict[AgentID, Observation],
        dict[AgentID, float],
        dict[AgentID, bool],
        dict[AgentID, bool],
        dict[AgentID, dict[str, Any]],
    ]:
        if self.game_state is None or not self.agents:
            raise RuntimeError("step() called before reset() or after the episode ended")
        if len(actions) != len(self.agents) or any(a not in actions for a in self.agents):
            missing = [agent for agent in self.agents if agent not in actions]
            unknown = [agent for agent in actions if agent not in self._index]
            raise ValueError(
                f"actions must name every live agent: missing {missing}, unknown {unknown}"
            )
        self._actions[0] = self._stack_actions(actions)
        fresh = tuple(empty_observation(self.params, team, 1) for team in (HOME, AWAY))
        views = ((fresh[HOME], self._globals[HOME]), (fresh[AWAY], self._globals[AWAY]))
        code, out = core.advance_and_observe(
            self.game_state,
            self._actions,
            self.params,
            views=views,
            auto_reset=False,
            out=self._step_out,
        )
        if code >= 0:
            raise core.team_non_finite_error(code, 1, self.params)
        done = bool(out.done[0])
        obs = self._split(fresh)
        rewards = dict(zip(self.agents, out.rewards[0].tolist(), strict=True))
        terminations = dict.fromkeys(self.agents, False)
        truncations = dict.fromkeys(self.agents, done)
        infos = self._infos(out.goals[0], done)
        if done:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _stack_actions(self, actions: dict[AgentID, np.ndarray]) -> np.ndarray:
        """All agents' actions as one checked [P, 2] array (agents never leave mid-episode)."""
        try:
            stacked = np.array([actions[agent] for agent in self.possible_agents], np.float64)
        except (ValueError, TypeError):
            stacked = np.empty(0)
        if stacked.shape != (len(self.possible_agents), 2):
            for agent in self.possible_agents:
                if np.shape(actions[agent]) != (2,):
                    raise ValueError(
                        f"action of {agent} must have shape (2,) = [move, rotate], "
                        f"got {np.shape(actions[agent])}"
                    )
        return core.check_actions(stacked, (len(self.possible_agents), 2))

    def _observations(self) -> dict[AgentID, Observation]:
        assert self.game_state is not None
        return self._split(
            tuple(
                observe(self.game_state, self.params, team, (None, self._globals[team]))[0]
                for team in (HOME, AWAY)
            )
        )

    def _split(self, team_obs: tuple[Observation, ...]) -> dict[AgentID, Observation]:
        """Per-agent observation dicts from each team's `[1, N_team, ...]` arrays."""
        result: dict[AgentID, Observation] = {}
        for agents, obs in zip(self._team_agents, team_obs, strict=True):
            if len(agents) == 1:  # one view per key; cheaper than list() of one row
                result[agents[0]] = player_observation(*(obs[key][0, 0] for key in OBS_KEYS))
                continue
            columns = [list(obs[key][0]) for key in OBS_KEYS]  # per key, a view per player
            for agent, *entries in zip(agents, *columns, strict=True):
                result[agent] = player_observation(*entries)
        return result

    def _infos(self, goals: np.ndarray, done: bool) -> dict[AgentID, dict[str, Any]]:
        assert self.game_state is not None
        home, away = self.game_state.score[0].tolist()
        home_goals, away_goals = goals.tolist()
        per_team: list[dict[str, Any]] = [
            {"score": (home, away), "goals": (home_goals, away_goals)},
            {"score": (away, home), "goals": (away_goals, home_goals)},
        ]
        if done:
            per_team[HOME]["outcome"] = 0.5 + 0.5 * float(np.sign(home - away))
            per_team[AWAY]["outcome"] = 1.0 - per_team[HOME]["outcome"]
        return {
            agent: per_team[team].copy()
            for team, agents in enumerate(self._team_agents)
            for agent in agents
        }

    def state(self) -> np.ndarray:
        """The home team's global state, flattened (PettingZoo's optional `state()`)."""
        if self.game_state is None:
            raise RuntimeError("state() called before reset()")
        _, glob = observe(self.game_state, self.params, HOME)
        return np.concatenate([v[0].ravel() for v in glob.values()])

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        if self.game_state is None:
            raise RuntimeError("render() called before reset()")
        from football_env.replay.render import render_frame

        return render_frame(self.game_state, self.params, game=0)

    def close(self) -> None:
        pass
