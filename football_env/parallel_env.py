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
of the batched core: one compiled call per step writes both teams' observations into a new
flat block (`observation.block_layout`), and each agent's arrays are views of it, so what a
caller keeps from a step stays as it was.

`TeamParallelEnv` is what it shares with `rcss_bridge`'s `RCSSParallelEnv` (the same game on
the RoboCup server): the agents and their spaces, seeding, the checks of `step`'s actions,
per-agent observations and infos, `state()`. A subclass plays the game (`_start`,
`_advance`) and gives the critic's `global_state`.
"""

from __future__ import annotations

from typing import Any, ClassVar, NamedTuple, Protocol

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from football_env import core
from football_env.observation import (
    OBS_DTYPE,
    OBS_KEYS,
    GlobalState,
    Observation,
    action_space,
    block_layout,
    block_views,
    observation_space,
    observe,
    player_observation,
)
from football_env.params import AWAY, HOME, TEAM_NAMES, EnvParams
from football_env.state import EnvState

AgentID = str
Shape = tuple[int, ...]
SCORE, GOALS, OUTCOME = "score", "goals", "outcome"  # the info keys of every agent


class TeamStep(Protocol):
    """One step of one game as the adapters read it (`rcss_bridge.env.game.GameStep` is one)."""

    @property
    def obs(self) -> tuple[Observation, Observation]: ...  # per team, each key [N_team, ...]

    @property
    def reward(self) -> np.ndarray: ...  # [P], home players then away

    @property
    def goals(self) -> np.ndarray: ...  # [2] goals of (home, away) in this step

    @property
    def score(self) -> np.ndarray: ...  # [2] the score after this step

    @property
    def done(self) -> bool: ...  # the episode ended: every agent is truncated


class _Step(NamedTuple):
    """A step of `FootballParallelEnv`'s game: its observations are views of `block`."""

    block: np.ndarray  # both teams' observations and global states (`block_layout`)
    params: EnvParams
    reward: np.ndarray
    goals: np.ndarray
    score: np.ndarray
    done: bool

    @property
    def obs(self) -> tuple[Observation, Observation]:
        (home, _), (away, _) = block_views(self.block, self.params, 1)
        return {k: v[0] for k, v in home.items()}, {k: v[0] for k, v in away.items()}


class TeamParallelEnv(ParallelEnv[AgentID, Observation, np.ndarray]):
    """A PettingZoo `ParallelEnv` of one game of two teams, agents `home_i` and `away_j`.

    Subclasses call `_setup(params, action_space)` and implement `_start(rng)` (a fresh
    episode), `_advance(actions [P, A])` (one step) and `global_state(team)`; `_extra_infos`
    adds info entries of their own.
    """

    def _setup(self, params: EnvParams, action_space: spaces.Box) -> None:
        n_home, n_away = params.team_sizes
        self.possible_agents = [f"{TEAM_NAMES[HOME]}_{i}" for i in range(n_home)] + [
            f"{TEAM_NAMES[AWAY]}_{i}" for i in range(n_away)
        ]
        self._team_agents = (self.possible_agents[:n_home], self.possible_agents[n_home:])
        self._agent_set = frozenset(self.possible_agents)
        self._agent_teams = [team for team, agents in enumerate(self._team_agents) for _ in agents]
        self._actions_shape = (len(self.possible_agents), action_space.shape[0])
        self._obs_spaces = {
            agent: observation_space(params, team)
            for team, agents in enumerate(self._team_agents)
            for agent in agents
        }
        self._action_space = action_space
        self._seeds = np.random.default_rng()
        self.agents: list[AgentID] = []

    def _start(self, rng: np.random.Generator) -> TeamStep:
        raise NotImplementedError

    def _advance(self, actions: np.ndarray) -> TeamStep:
        raise NotImplementedError

    def global_state(self, team: int) -> GlobalState:
        """`team`'s critic state now: `ball [5]`, `team [N, 10]`, `opponents [N_opp, 10]`."""
        raise NotImplementedError

    def _extra_infos(self, step: TeamStep) -> dict[str, Any]:
        """Info entries every agent gets besides score, goals and outcome."""
        return {}

    def observation_space(self, agent: AgentID) -> spaces.Space:
        return self._obs_spaces[agent]

    def action_space(self, agent: AgentID) -> spaces.Space:
        return self._action_space

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[AgentID, Observation], dict[AgentID, dict[str, Any]]]:
        if seed is not None:
            self._seeds = np.random.default_rng(seed)
        step = self._start(self._seeds)
        self.agents = list(self.possible_agents)
        return self._observations(step), self._infos(step)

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
        if actions.keys() != self._agent_set:  # the usual case, every agent, needs no listing
            self._check_agents(actions)
        out = self._advance(self._stack_actions(actions))
        agents = self.agents
        rewards = dict(zip(agents, out.reward.tolist(), strict=True))
        terminations = dict.fromkeys(agents, False)
        truncations = dict.fromkeys(agents, bool(out.done))
        obs, infos = self._observations(out), self._infos(out)
        if out.done:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """The home team's global state, flattened (PettingZoo's optional `state()`)."""
        return np.concatenate([value.ravel() for value in self.global_state(HOME).values()])

    def _check_agents(self, actions: dict[AgentID, np.ndarray]) -> None:
        """Raise unless `actions` names every live agent and no other."""
        missing = [agent for agent in self.agents if agent not in actions]
        unknown = [agent for agent in actions if agent not in self._obs_spaces]
        if missing or unknown:
            raise ValueError(
                f"actions must name every live agent: missing {missing}, unknown {unknown}"
            )

    def _stack_actions(self, actions: dict[AgentID, np.ndarray]) -> np.ndarray:
        """All agents' actions as one [P, A] float64 array, each checked for its shape."""
        try:
            stacked = np.array(list(map(actions.__getitem__, self.possible_agents)), np.float64)
        except (ValueError, TypeError):
            stacked = np.empty(0)
        if stacked.shape != self._actions_shape:  # find the agent to name
            size = self._actions_shape[1]
            meaning = " = [move, rotate]" if size == 2 else ""
            for agent in self.possible_agents:
                if np.shape(actions[agent]) != (size,):
                    raise ValueError(
                        f"action of {agent} must have shape ({size},){meaning}, "
                        f"got {np.shape(actions[agent])}"
                    )
        return stacked

    def _observations(self, step: TeamStep) -> dict[AgentID, Observation]:
        """Each agent's observation of `step` (a subclass may have a faster way)."""
        return self._split(step.obs)

    def _split(self, team_obs: tuple[Observation, Observation]) -> dict[AgentID, Observation]:
        """Per-agent observation dicts from each team's `[N_team, ...]` arrays."""
        result: dict[AgentID, Observation] = {}
        for agents, obs in zip(self._team_agents, team_obs, strict=True):
            if len(agents) == 1:  # one view per key; cheaper than iterating one row
                result[agents[0]] = player_observation(*(obs[key][0] for key in OBS_KEYS))
            else:  # iterating a key's array gives a view per player
                per_player = map(player_observation, *map(obs.__getitem__, OBS_KEYS))
                result.update(zip(agents, per_player, strict=True))
        return result

    def _infos(self, step: TeamStep) -> dict[AgentID, dict[str, Any]]:
        home, away = step.score.tolist()
        home_goals, away_goals = step.goals.tolist()
        per_team: list[dict[str, Any]] = [
            {SCORE: (home, away), GOALS: (home_goals, away_goals)},
            {SCORE: (away, home), GOALS: (away_goals, home_goals)},
        ]
        extra = self._extra_infos(step)
        if extra:
            for team in per_team:
                team.update(extra)
        if step.done:
            per_team[HOME][OUTCOME] = 0.5 + 0.5 * float(np.sign(home - away))
            per_team[AWAY][OUTCOME] = 1.0 - per_team[HOME][OUTCOME]
        own_copies = map(dict.copy, map(per_team.__getitem__, self._agent_teams))
        return dict(zip(self.possible_agents, own_copies, strict=True))  # a dict per agent


class FootballParallelEnv(TeamParallelEnv):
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
        self._setup(self.params, action_space())
        self._step_out = core.empty_step_output(1, self.params.num_players)  # reused
        self._block_size, teams = block_layout(self.params, 1)
        # Per team, its agents and where each observation entry (`OBS_KEYS` order) lies in a
        # step's block: its slice and the shape to view that as, `[N_team, ...]`, or for a
        # team of one the player's own shape (None for a 1-D one, which the slice has).
        self._agent_entries: list[tuple[list[AgentID], list[tuple[slice, Shape | None]]]] = []
        for agents, (obs_entries, _) in zip(self._team_agents, teams, strict=True):
            if len(agents) == 1:  # shapes [1, 1, ...]
                entries = [
                    (at, shape[2:] if len(shape) > 3 else None) for _, at, shape in obs_entries
                ]
            else:
                entries = [(at, shape[1:]) for _, at, shape in obs_entries]
            self._agent_entries.append((agents, entries))
        self.game_state: EnvState | None = None

    def _start(self, rng: np.random.Generator) -> TeamStep:
        self.game_state = state = core.reset(self.params, 1, int(rng.integers(2**63)))
        block = np.empty(self._block_size, OBS_DTYPE)
        for team, views in enumerate(block_views(block, self.params, 1)):
            observe(state, self.params, team, views)
        no_goals = np.zeros(2, dtype=np.int64)
        rewards = np.zeros(self.params.num_players, dtype=np.float32)
        return _Step(block, self.params, rewards, no_goals, state.score[0], False)

    def _advance(self, actions: np.ndarray) -> TeamStep:
        state = self.game_state
        assert state is not None
        # A new block every step: the observations handed out are views of it, so they stay
        # as they were when later steps write blocks of their own.
        block = np.empty(self._block_size, OBS_DTYPE)
        code, out = core.advance_and_observe_block(
            state,
            core.check_actions(actions, self._actions_shape)[np.newaxis],  # a batch of one
            self.params,
            block,
            auto_reset=False,
            out=self._step_out,
        )
        if code >= 0:
            raise core.team_non_finite_error(code, 1, self.params)
        done = bool(out.done[0])
        return _Step(block, self.params, out.rewards[0], out.goals[0], state.score[0], done)

    def _observations(self, step: TeamStep) -> dict[AgentID, Observation]:
        """Each agent's observation: views of the step's block, as few calls as can make them."""
        assert isinstance(step, _Step)
        block = step.block
        result: dict[AgentID, Observation] = {}
        for agents, entries in self._agent_entries:
            arrays = [
                block[where] if shape is None else block[where].reshape(shape)
                for where, shape in entries
            ]
            if len(agents) == 1:
                result[agents[0]] = player_observation(*arrays)
            else:  # iterating an [N_team, ...] array gives a view per player
                result.update(zip(agents, map(player_observation, *arrays), strict=True))
        return result

    def global_state(self, team: int) -> GlobalState:
        """`team`'s critic state now, as `observe` gives it for a batch of one game."""
        if self.game_state is None:
            raise RuntimeError("state() called before reset()")
        _, glob = observe(self.game_state, self.params, team)
        return {key: value[0] for key, value in glob.items()}

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        if self.game_state is None:
            raise RuntimeError("render() called before reset()")
        from football_env.replay.render import render_frame

        return render_frame(self.game_state, self.params, game=0)

    def close(self) -> None:
        pass
