"""`FootballTorchRLEnv`: B football_env games as one batched TorchRL environment.

    env = FootballTorchRLEnv(64, EnvParams.for_team_size(2), opponent="naive")
    td = env.rollout(400)                      # [64, 400]: td["home", "observation", "ball"]
    check_env_specs(env)

    zoo = load_contestant(parse_team("zoo:2v2")).who           # mappo.evaluation.contestants
    away = make_player(zoo, params=params, team=AWAY, num_games=64)  # mappo.algorithm.players
    env = FootballTorchRLEnv(64, params, opponent=away)         # against a trained team

The learning side's players form one group, `home` (`[B, N_home]`: its `observation` is
football_env's per-player observation dict, its `self` entry named `own`; its `action` the
`[move, rotate]` in [-1, 1]²; its `reward` `[..., 1]`); the other side is a handcrafted
team (`opponent`, by name), any `Opponent` (a trained team, as above) or, with
`opponent=None`, a second group, `away`, played by the caller. `done`, `terminated` and
`truncated` are per game (`[B, 1]`): every episode ends by its time limit, so a done game is
truncated, never terminated.

football_env restarts a finished game inside its step, all games in step (they start
together and last `episode_length` steps): the observation that comes with `done` is
already the next episode's first, and a reset asked for the done games (`_reset`) hands out
that observation. A reset without `_reset` starts fresh episodes in every game.
Needs torchrl (`pip install -e ".[torchrl]"`).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from football_env.observation import (
    OPPONENTS_MASK,
    TEAMMATES_MASK,
    Observation,
    obs_shapes,
)
from football_env.params import AWAY, HOME, TEAM_NAMES, EnvParams
from football_env.teams import Team, make_team
from football_env.vector_env import VecStep, VectorFootballEnv

DONE_KEYS = ("done", "terminated", "truncated")
# football_env's observation keys, but `self`: a TorchRL spec cannot hold a key of that name
RENAMED = {"self": "own"}


class Opponent(Protocol):
    """Whoever plays the away side: actions `[B, N_away, 2]` for its observations and the
    games whose episode starts now (`starts [B]`; mappo's players are one)."""

    def act(self, obs: Observation, starts: np.ndarray) -> np.ndarray: ...


class _Handcrafted:
    """A handcrafted team as an `Opponent` (it keeps no state across episodes)."""

    def __init__(self, team: Team) -> None:
        self.team = team

    def act(self, obs: Observation, starts: np.ndarray) -> np.ndarray:
        return self.team.act(obs)


class FootballTorchRLEnv(EnvBase):
    """`num_games` games of `params` (2v2 by default) against `opponent` (a handcrafted
    team's name, or None for a second group); `seed` seeds the games and the opponent."""

    def __init__(
        self,
        num_games: int,
        params: EnvParams | None = None,
        *,
        opponent: str | Opponent | None = "naive",
        seed: int = 0,
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__(device=device, batch_size=torch.Size([num_games]))
        self.params = params or EnvParams.for_team_size(2)
        self.games = VectorFootballEnv(num_games, self.params, seed=seed)
        if isinstance(opponent, str):
            opponent = _Handcrafted(make_team(opponent, self.params, AWAY, seed=seed))
        self.opponent: Opponent | None = opponent
        self.teams = (HOME,) if self.opponent is not None else (HOME, AWAY)
        self._seed = seed
        self._last: VecStep | None = None
        self._starts = np.ones(num_games, dtype=bool)  # [B] episodes that start now
        self._make_specs()

    @property
    def groups(self) -> tuple[str, ...]:
        """The agent groups: `home`, and `away` when the caller plays it."""
        return tuple(TEAM_NAMES[team] for team in self.teams)

    def _make_specs(self) -> None:
        b = tuple(self.batch_size)
        observation, action, reward = {}, {}, {}
        for team, group in zip(self.teams, self.groups, strict=True):
            agents = (*b, self.params.team_sizes[team])
            keys = {
                RENAMED.get(key, key): (
                    Bounded(0.0, 1.0, shape=(*agents, *shape), dtype=torch.float32)
                    if key in (TEAMMATES_MASK, OPPONENTS_MASK)
                    else Unbounded(shape=(*agents, *shape), dtype=torch.float32)
                )
                for key, shape in obs_shapes(self.params, team).items()
            }
            observation[group] = Composite(
                {"observation": Composite(keys, shape=agents)}, shape=agents
            )
            action[group] = Composite(
                {"action": Bounded(-1.0, 1.0, shape=(*agents, 2), dtype=torch.float32)},
                shape=agents,
            )
            reward[group] = Composite(
                {"reward": Unbounded(shape=(*agents, 1), dtype=torch.float32)}, shape=agents
            )
        self.observation_spec = Composite(observation, shape=b)
        self.action_spec = Composite(action, shape=b)
        self.reward_spec = Composite(reward, shape=b)
        self.done_spec = Composite(
            {key: Categorical(2, shape=(*b, 1), dtype=torch.bool) for key in DONE_KEYS}, shape=b
        )

    def _set_seed(self, seed: int | None) -> None:
        self._seed = 0 if seed is None else int(seed)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        if self._last is None or tensordict is None or "_reset" not in tensordict:
            self._last = self.games.reset(seed=self._seed)
            self._seed += 1
            self._starts[:] = True
        # done games restarted inside the step that ended them: their first observation is
        # the last step's
        return self._output(self._last, done=np.zeros(self.games.num_games, dtype=bool))

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        assert self._last is not None, "reset() first"
        actions = [tensordict[group, "action"].detach().cpu().numpy() for group in self.groups]
        if self.opponent is None:
            away = actions[1]
        else:
            away = self.opponent.act(self._last.obs[AWAY], self._starts)
        self._last = self.games.step(actions[0], away)
        self._starts = self._last.done.copy()  # finished games restarted in the step
        out = self._output(self._last, done=self._last.done)
        for team, group in zip(self.teams, self.groups, strict=True):
            reward = torch.from_numpy(self._last.reward[team].astype(np.float32, copy=False))
            out[group, "reward"] = reward.unsqueeze(-1).to(self.device)
        return out

    def _output(self, step: VecStep, *, done: np.ndarray) -> TensorDictBase:
        flags = torch.from_numpy(done.copy()).unsqueeze(-1).to(self.device)
        out = TensorDict(
            {
                "done": flags,
                "terminated": torch.zeros_like(flags),  # episodes end by their time limit
                "truncated": flags.clone(),
            },
            batch_size=self.batch_size,
            device=self.device,
        )
        for team, group in zip(self.teams, self.groups, strict=True):
            agents = (*self.batch_size, self.params.team_sizes[team])
            out[group] = TensorDict(
                {"observation": self._observation(step.obs[team], agents)},
                batch_size=agents,
                device=self.device,
            )
        return out

    def _observation(self, obs: Observation, agents: tuple[int, ...]) -> TensorDict:
        arrays = {
            RENAMED.get(key, key): torch.from_numpy(np.array(value, dtype=np.float32))
            for key, value in obs.items()
        }
        return TensorDict(arrays, batch_size=agents, device=self.device)
