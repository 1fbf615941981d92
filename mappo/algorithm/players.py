"""Players: whoever decides one team's actions in a batch of games — a policy or a bot.

Both take the team's observation arrays `[B, N_team, ...]` and the episode-start flags `[B]`
and return actions `[B, N_team, A]` (A = 2, `[move, rotate]`; 11 for a policy of the RoboCup
server's hybrid mode); a `PolicyPlayer` runs ONE forward pass for all players of
all games and carries their LSTM states.

`rcss_naive` (`rcss_bridge.env.config.RCSS_TEAMS`) is the rcss naive team
(`rcss_bridge.naive`): it plays on the RoboCup server only, where the env runs it from its
players' own server messages (`RcssEnvConfig.scripted`, `rcss_script`); its
`ScriptedPlayer` here only fills that side's ignored actions.
So does an external RoboCup team, `ext=/path/to/start.sh` (`rcss_bridge.server.external`: a
program of its own, e.g. helios-base), which the env launches against that side.
"""

from __future__ import annotations

from typing import Final, Protocol

import numpy as np
import torch

from football_env.observation import OBS_KEYS, Observation
from football_env.params import AWAY, HOME, EnvParams
from football_env.teams import Team, make_team
from mappo.config.simulator import BOTS_PLAY_SIMPLE
from mappo.networks.policy import ACTION_SIZE, LSTMState, Policy
from rcss_bridge.env.config import rcss_script

SERVER_ONLY: Final = (
    "the rcss naive team and external teams (ext=) play on the RoboCup server only: set "
    "simulator.name=rcss (simulator=SimulatorConfig(name='rcss'))"
)


class Player(Protocol):
    def act(self, obs: Observation, starts: np.ndarray) -> np.ndarray:
        """Actions [B, N_team, A] for observations [B, N_team, ...] and starts [B]."""
        ...


class PolicyPlayer:
    """A policy playing every player of one team in `num_games` games."""

    def __init__(
        self,
        policy: Policy,
        *,
        num_games: int,
        team_size: int,
        generator: torch.Generator | None = None,
        deterministic: bool = False,
    ) -> None:
        self.policy = policy
        self.num_games, self.team_size = num_games, team_size
        self.generator = generator
        self.deterministic = deterministic
        self.lstm: LSTMState = policy.initial_state(num_games * team_size)
        self.log_prob: np.ndarray | None = None  # [M] of the last `act`

    def act(
        self, obs: Observation, starts: np.ndarray, flat: Observation | None = None
    ) -> np.ndarray:
        """`flat`, if given, holds `obs` already reshaped to `[M, ...]` (C-contiguous)."""
        if flat is None:
            m = self.num_games * self.team_size
            flat = {key: obs[key].reshape(m, *obs[key].shape[2:]) for key in OBS_KEYS}
        player_starts = np.repeat(starts, self.team_size).astype(np.float32)
        action, log_prob, self.lstm = self.policy.act(
            {key: torch.from_numpy(flat[key]) for key in OBS_KEYS},
            self.lstm,
            starts=torch.from_numpy(player_starts),
            deterministic=self.deterministic,
            generator=self.generator,
        )
        self.log_prob = log_prob.numpy()
        return action.numpy().reshape(self.num_games, self.team_size, -1)


class BotPlayer:
    """A handcrafted team; its memory is cleared when all games start a new episode."""

    def __init__(self, team: Team) -> None:
        self.team = team

    def act(self, obs: Observation, starts: np.ndarray) -> np.ndarray:
        if starts.all():
            self.team.reset()
        return self.team.act(obs)


class ScriptedPlayer:
    """A side the server env plays itself (`RCSS_TEAMS`): zero actions, which it ignores."""

    def __init__(self, *, num_games: int, team_size: int, action_size: int = 2) -> None:
        self.shape = (num_games, team_size, action_size)

    def act(self, obs: Observation, starts: np.ndarray) -> np.ndarray:
        return np.zeros(self.shape, dtype=np.float32)


def make_player(
    who: Policy | str,
    *,
    params: EnvParams,
    team: int,
    num_games: int,
    seed: int = 0,
    deterministic: bool = False,
    on_server: bool = False,
    action_size: int = 2,
) -> PolicyPlayer | BotPlayer | ScriptedPlayer:
    """A player for `team` from a policy, a handcrafted team name or, for games `on_server`
    (the RoboCup server), an `RCSS_TEAMS` name, in games whose actions have `action_size`
    values (2, `[move, rotate]`; 11 on the server's hybrid mode); a `ValueError` for a
    team that cannot play them."""
    if rcss_script(who) is not None:
        if not on_server:
            raise ValueError(f"{who!r}: {SERVER_ONLY}")
        return ScriptedPlayer(
            num_games=num_games, team_size=params.team_sizes[team], action_size=action_size
        )
    if isinstance(who, str):
        if action_size != ACTION_SIZE:
            raise ValueError(f"{who!r} {BOTS_PLAY_SIMPLE}")
        return BotPlayer(make_team(who, params, team, seed=seed))
    check_action_size(who, action_size)
    return PolicyPlayer(
        who,
        num_games=num_games,
        team_size=params.team_sizes[team],
        generator=torch.Generator().manual_seed(seed),
        deterministic=deterministic,
    )


def check_action_size(policy: Policy, action_size: int) -> None:
    """A `ValueError` unless `policy` plays actions of `action_size` values."""
    if policy.config.action_size != action_size:
        raise ValueError(
            f"a policy of {policy.config.action_size} action values cannot play games of "
            f"{action_size} (it was trained with the other simulator.action_mode)"
        )


SIDE_SEED_STRIDE = 7  # the side `s` player of a match seeded `seed` draws from `seed + 7 s`


def make_players(
    home: Policy | str,
    away: Policy | str,
    *,
    params: EnvParams,
    num_games: int,
    seed: int = 0,
    deterministic: bool = False,
    on_server: bool = False,
    action_size: int = 2,
) -> tuple[Player, Player]:
    """Both sides' players of a match seeded `seed` (how evaluations and videos seed them);
    `on_server`: the games run on the RoboCup server (`RCSS_TEAMS` may play), with actions
    of `action_size` values."""
    home_player, away_player = (
        make_player(
            who,
            params=params,
            team=side,
            num_games=num_games,
            seed=seed + SIDE_SEED_STRIDE * side,
            deterministic=deterministic,
            on_server=on_server,
            action_size=action_size,
        )
        for side, who in ((HOME, home), (AWAY, away))
    )
    return home_player, away_player
