"""`VectorFootballEnv`: B games behind one object, arrays shaped `[B, N_team, ...]` per team.

This is the API rollout workers use: one call steps every game, each team's arrays come out
ready for one batched forward pass of that team's policy.

    env = VectorFootballEnv(num_games=64, params=EnvParams.for_team_size(11), seed=0)
    out = env.reset()
    while True:
        home = policy(out.obs[HOME])            # [64, 11, 2]
        away = bot(out.obs[AWAY])               # [64, 11, 2]
        out = env.step(home, away)
        out.reward[HOME], out.done, out.final_score[out.done]

Finished games restart inside `step`; where `out.done` is set, `out.obs` already shows the new
episode and `out.final_score` / `out.outcome` describe the one that ended.

`VectorEnv` is the contract: what rollout workers, evaluations and tournaments use of a
batched env. `VectorFootballEnv` implements it, and so does `rcss_bridge`'s `RCSSVectorEnv`
(the same games on the RoboCup server), so everything above the env runs on either without
knowing which.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar

import numpy as np
from gymnasium import spaces

from football_env import core
from football_env.observation import (
    GlobalState,
    Observation,
    action_space,
    empty_global_state,
    empty_observation,
    observation_space,
    observe,
)
from football_env.params import AWAY, HOME, TEAM_NAMES, EnvParams
from football_env.state import EnvState


@dataclass(frozen=True)
class VecStep:
    """One step of all games. Tuples are indexed by team (`HOME`, `AWAY`)."""

    obs: tuple[Observation, Observation]  # each key [B, N_team, ...]
    global_state: tuple[GlobalState, GlobalState]  # each key [B, ...]
    reward: tuple[np.ndarray, np.ndarray]  # [B, N_team] float32
    done: np.ndarray  # [B] bool: the episode ended with this step (the game restarted)
    truncated: np.ndarray  # [B] bool: done, but cut short (a server fault), not a real end
    goals: np.ndarray  # [B, 2] int64, goals of (home, away) in this step
    score: np.ndarray  # [B, 2] int64, score of the episode now running
    final_score: np.ndarray  # [B, 2] int64, score after this step, before any restart

    @property
    def outcome(self) -> np.ndarray:
        """[B, 2] win 1 / draw 0.5 / loss 0 from `final_score`; meaningful where `done`."""
        return core.outcome(self.final_score)


class VectorEnv(Protocol):
    """A batch of `num_games` games stepped together (`VectorFootballEnv`, `RCSSVectorEnv`).

    Actions are `[B, N_team, 2]` `[move, rotate]` per team; observations and global states
    `football_env.observation`'s, per team. Where `done`, the game has restarted: the step's
    `obs` shows the new episode. `snapshot()` and `played` are what per-step statistics read:
    the true state before a step, and what every player did in it.
    """

    params: EnvParams
    num_games: int
    failures: int  # episodes a simulator fault cut short so far (0 in football_env)
    missed_cycles: int  # server cycles run without some player's commands (0 here)

    @property
    def team_sizes(self) -> tuple[int, int]: ...

    def observation_space(self, team: int) -> spaces.Dict: ...

    @property
    def action_space(self) -> spaces.Box: ...

    def reset(self, seed: int | None = None) -> VecStep: ...

    def step(self, home_actions: np.ndarray, away_actions: np.ndarray) -> VecStep: ...

    def set_shaping(self, enabled: bool) -> None: ...

    def snapshot(self) -> EnvState:
        """A copy of every game's true state now, in football_env's world frame and pitch."""
        ...

    @property
    def played(self) -> tuple[np.ndarray, np.ndarray]:
        """What every player did in the last step as `[move, rotate]`, (home, away)."""
        ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, saved: Mapping[str, Any]) -> VecStep: ...

    def park(self) -> None:
        """The caller will not step for a while (a learner update, an evaluation): keep what
        runs the games alive until the next step (servers; nothing in football_env)."""
        ...

    def close(self) -> None:
        """Stop what the env runs (processes, servers)."""
        ...


_Env = TypeVar("_Env", bound="BatchedEnv")


class BatchedEnv:
    """What the batched envs share: sizes, spaces, the shaping switch, `with` closing.

    A subclass sets `params` and `num_games` and implements the rest of `VectorEnv`.
    """

    params: EnvParams
    num_games: int
    failures: int = 0  # episodes a simulator fault cut short so far: none in football_env
    missed_cycles: int = 0  # server cycles run without some player's commands: none here

    @property
    def team_sizes(self) -> tuple[int, int]:
        return self.params.team_sizes

    def observation_space(self, team: int) -> spaces.Dict:
        """The space of one player's observation of `team`."""
        return observation_space(self.params, team)

    @property
    def action_space(self) -> spaces.Box:
        """The space of one player's action: `[move, rotate]`."""
        return action_space()

    def set_shaping(self, enabled: bool) -> None:
        """Switch the shaped reward terms on or off (the trainer's curriculum)."""
        self.params = self.params.replace(shaping=bool(enabled))

    def park(self) -> None:
        """No step for a while; nothing to keep alive here."""

    def close(self) -> None:
        """Stop what the env runs; nothing here."""

    def __enter__(self: _Env) -> _Env:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


class VectorFootballEnv(BatchedEnv):
    """A batch of `num_games` football games stepped together.

    With `copy=False` the returned arrays are buffers that the next `step` overwrites (the
    fast path for rollout workers that copy into their own storage); the default hands out
    fresh arrays, as gymnasium's vector envs do.
    """

    def __init__(
        self,
        num_games: int,
        params: EnvParams | None = None,
        *,
        seed: int = 0,
        copy: bool = True,
    ) -> None:
        if num_games < 1:
            raise ValueError(f"num_games must be >= 1, got {num_games}")
        self.params = params if params is not None else EnvParams()
        self.num_games = num_games
        self.copy = copy
        self._seed = seed
        self._actions = np.empty((num_games, self.params.num_players, 2))
        self._buffers = (self._empty_views(HOME), self._empty_views(AWAY))
        self.state: EnvState = core.reset(self.params, num_games, seed)

    def _empty_views(self, team: int) -> tuple[Observation, GlobalState]:
        return (
            empty_observation(self.params, team, self.num_games),
            empty_global_state(self.params, team, self.num_games),
        )

    def snapshot(self) -> EnvState:
        """A copy of the games' state now (`state` is the live one that `step` advances)."""
        return self.state.copy()

    @property
    def played(self) -> tuple[np.ndarray, np.ndarray]:
        """The actions of the last step (home [B, N_home, 2], away [B, N_away, 2]), copies."""
        n_home = self.team_sizes[HOME]
        return self._actions[:, :n_home].copy(), self._actions[:, n_home:].copy()

    def reset(self, seed: int | None = None) -> VecStep:
        """Start fresh episodes in every game (from `seed`, else the next seed in line)."""
        self._seed = self._seed + 1 if seed is None else seed
        self.state = core.reset(self.params, self.num_games, self._seed)
        return self._current()

    def state_dict(self) -> dict[str, Any]:
        """The games in progress (copies of the state's arrays), the next seed in line and
        the shaping switch: what `load_state_dict` needs to continue them exactly."""
        arrays = {
            f.name: getattr(self.state, f.name).copy() for f in dataclasses.fields(self.state)
        }
        return {"state": arrays, "seed": self._seed, "shaping": self.params.shaping}

    def load_state_dict(self, saved: Mapping[str, Any]) -> VecStep:
        """Continue the games of a `state_dict` (same number of games and team sizes);
        returns their observations now, with zero rewards, as `reset` does."""
        arrays = {k: _like(v, getattr(self.state, k)) for k, v in saved["state"].items()}
        for f in dataclasses.fields(EnvState):  # a state saved before the field existed
            arrays.setdefault(f.name, getattr(self.state, f.name).copy())
        state = EnvState(**arrays)
        if len(state.t) != self.num_games:
            raise ValueError(f"the saved state has {len(state.t)} games, this env {self.num_games}")
        state.validate(self.params)
        self.state = state
        self._seed = int(saved["seed"])
        self.set_shaping(bool(saved["shaping"]))
        return self._current()

    def step(self, home_actions: np.ndarray, away_actions: np.ndarray) -> VecStep:
        """Step every game with `[B, N_team, 2]` actions per team."""
        b = self.num_games
        n_home, n_away = self.team_sizes
        self._actions[:, :n_home] = core.check_actions(
            home_actions, (b, n_home, 2), f"{TEAM_NAMES[HOME]} actions"
        )
        self._actions[:, n_home:] = core.check_actions(
            away_actions, (b, n_away, 2), f"{TEAM_NAMES[AWAY]} actions"
        )
        code, out = core.advance_and_observe(
            self.state, self._actions, self.params, views=self._buffers
        )
        if code >= 0:
            raise core.team_non_finite_error(code, b, self.params)
        rewards = (out.rewards[:, :n_home], out.rewards[:, n_home:])
        return self._output(rewards, out.done, out.goals, out.final_score, observed=True)

    def _current(self) -> VecStep:
        """The observations of the state as it is, with no step taken (zero rewards)."""
        b = self.num_games
        zeros = np.zeros((b, 2), dtype=np.int64)
        rewards = tuple(np.zeros((b, n), dtype=np.float32) for n in self.team_sizes)
        return self._output(rewards, np.zeros(b, dtype=bool), zeros, zeros.copy())

    def _output(
        self,
        rewards: tuple[np.ndarray, ...],
        done: np.ndarray,
        goals: np.ndarray,
        final_score: np.ndarray,
        observed: bool = False,
    ) -> VecStep:
        views = list(self._buffers)
        if not observed:
            views = [observe(self.state, self.params, team, views[team]) for team in (0, 1)]
        if self.copy:
            views = [
                ({k: v.copy() for k, v in obs.items()}, {k: v.copy() for k, v in glob.items()})
                for obs, glob in views
            ]
        return VecStep(
            obs=(views[0][0], views[1][0]),
            global_state=(views[0][1], views[1][1]),
            reward=(rewards[0], rewards[1]),
            done=done,
            truncated=np.zeros_like(done),  # football_env's games always run to their end
            goals=goals,
            score=self.state.score.copy(),
            final_score=final_score,
        )


def _like(saved: Any, current: np.ndarray) -> np.ndarray:
    """`saved` as an array of `current`'s dtype: cast, or viewed when only the signedness of
    the same bits differs (uint64 keys stored as int64)."""
    value = np.array(saved)
    if value.dtype == current.dtype:
        return value
    if value.dtype.kind in "iu" and value.dtype.itemsize == current.dtype.itemsize:
        return value.view(current.dtype)
    return value.astype(current.dtype)
