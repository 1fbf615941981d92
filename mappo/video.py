"""A video of one game of a trained policy against a handcrafted team (or another policy).

    record_policy_match(policy, "naive", params=params, path=out / "match.mp4", seed=0)

The policy plays every home player with batched inference (`PolicyPlayer`), sampling its
actions like in evaluation; the game is game 0 of `core.reset(params, 1, seed)`, one episode,
drawn by `football_env.render` (kick-off frame plus one frame per step).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from football_env.observation import Observation
from football_env.params import AWAY, HOME, EnvParams
from football_env.render import record_match, write_video
from mappo.networks.policy import Policy
from mappo.players import Player, make_player

POLICY_NAME = "policy"  # the home team's name in the video's header


class _OneGame:
    """A `Player` as `render.record_match` calls it: one game, the first call starts it."""

    def __init__(self, player: Player) -> None:
        self.player = player
        self.starts = np.ones(1, dtype=bool)  # [1]

    def act(self, obs: Observation) -> np.ndarray:
        actions = self.player.act(obs, self.starts)  # [1, N_team, 2]
        self.starts = np.zeros(1, dtype=bool)
        return actions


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
    params = params.replace(shaping=False)
    home, away = (
        _OneGame(
            make_player(
                who,
                params=params,
                team=side,
                num_games=1,
                seed=seed + 7 * side,
                deterministic=deterministic,
            )
        )
        for side, who in ((HOME, policy), (AWAY, opponent))
    )
    names = (POLICY_NAME, opponent if isinstance(opponent, str) else POLICY_NAME)
    frames = record_match(params, home, away, seed=seed, team_names=names)
    path = Path(path)
    write_video(frames, path, fps=fps)
    return path
