"""Recordings and videos of a trained policy's games against a handcrafted team or a policy.

    recording = record_policy_game(policy, "naive", params=params, seed=0)
    record_policy_match(policy, "naive", params=params, path=out / "match.mp4", seed=0)

The policy plays every home player with batched inference (`PolicyPlayer`), sampling its
actions like in evaluation, with the players seeded as `mappo.evaluation.games.evaluate` seeds them:
game `game` of a batch of `num_games` from `seed` is that game of an evaluation with the same
arguments. A video is the game's `football_env.replay.recording.MatchRecording` drawn by
`football_env.replay.render` (kick-off frame plus one frame per step).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from football_env.observation import Observation
from football_env.params import EnvParams
from football_env.replay.recording import MatchRecording, record_match
from football_env.replay.render import render_recording, write_video
from mappo.algorithm.players import Player, make_players
from mappo.networks.policy import Policy

POLICY_NAME = "policy"  # a policy's name in the video's header


class _Episode:
    """A `Player` as `football_env.replay.recording.play_states` calls it: one episode of a batch,
    the first call starts it."""

    def __init__(self, player: Player, num_games: int) -> None:
        self.player = player
        self.starts = np.ones(num_games, dtype=bool)  # [B]

    def act(self, obs: Observation) -> np.ndarray:
        actions = self.player.act(obs, self.starts)  # [B, N_team, 2]
        self.starts = np.zeros_like(self.starts)
        return actions


def record_policy_game(
    policy: Policy,
    opponent: Policy | str,
    *,
    params: EnvParams,
    seed: int = 0,
    deterministic: bool = False,
    num_games: int = 1,
    game: int = 0,
) -> MatchRecording:
    """Play `policy` (home) against `opponent` (away) for one episode of `num_games` games
    and record game `game`. Shaping is off, as in evaluation."""
    params = params.replace(shaping=False)
    players = make_players(
        policy,
        opponent,
        params=params,
        num_games=num_games,
        seed=seed,
        deterministic=deterministic,
    )
    home, away = (_Episode(player, num_games) for player in players)
    names = (POLICY_NAME, opponent if isinstance(opponent, str) else POLICY_NAME)
    return record_match(
        params, home, away, seed=seed, num_games=num_games, game=game, team_names=names
    )


def record_policy_match(
    policy: Policy,
    opponent: Policy | str,
    *,
    params: EnvParams,
    path: str | Path,
    seed: int = 0,
    fps: float = 20,
    deterministic: bool = False,
) -> Path:
    """Play `policy` (home) against `opponent` (away) for one episode and write `path`
    (.mp4 or .gif); returns the path. Shaping is off, as in evaluation."""
    recording = record_policy_game(
        policy, opponent, params=params, seed=seed, deterministic=deterministic
    )
    path = Path(path)
    write_video(render_recording(recording), path, fps=fps)
    return path
