"""Observation filters: change what a team sees before its player acts.

`keep_nearest_to_ball` is the paper's transfer experiment: a policy trained at 2v2 sees
three other players (one teammate, two opponents); in 11v11 it can be shown only the three
other players nearest the ball, so that its input looks like the game it learned.

For every player i of the team, the other players of the match (its teammates and all
opponents, together) are ranked by their true distance to the ball, and only the `k`
nearest stay visible; the rest are masked out exactly as if they were outside the vision cone
(mask 0, features 0). A player that was not visible stays invisible: the filter only hides.
Ties are broken in observation order (teammates in shirt order, then opponents in shirt
order). The player's own entries (`self`, `ball`) are untouched, and a player is never one of
its own "others", so the set differs from player to player when i is itself near the ball.

    obs_filter = nearest_to_ball(3)
    obs = obs_filter(out.obs[team], out.global_state[team])

The true positions come from the team's global state (the critic's input), which both the
simulator and the RoboCup bridge provide; distances do not depend on the canonical frame.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from football_env.observation import (
    G_BALL,
    G_OPPONENTS,
    G_TEAM,
    OPPONENTS,
    OPPONENTS_MASK,
    TEAMMATES,
    TEAMMATES_MASK,
    GlobalState,
    Observation,
)
from football_env.params import LENGTH_SCALE, WIDTH_SCALE

ObservationFilter = Callable[[Observation, GlobalState], Observation]


def others_index(team_size: int) -> np.ndarray:
    """`[N, N - 1]`: row i lists the teammates of player i in shirt order (i left out), the
    order of `obs["teammates"]`. others_index(3) = [[1, 2], [0, 2], [0, 1]]."""
    players = np.arange(team_size)
    return np.array([players[players != i] for i in players], dtype=np.int64).reshape(
        team_size, team_size - 1
    )


def keep_nearest_to_ball(
    obs: Observation,
    *,
    ball_pos: np.ndarray,
    team_pos: np.ndarray,
    opp_pos: np.ndarray,
    k: int,
) -> Observation:
    """`obs` with only the `k` other players nearest the ball visible to each player.

    obs       # a team's observation: teammates [B, N, N - 1, F], teammates_mask [B, N, N - 1],
              # opponents [B, N, N_opp, F], opponents_mask [B, N, N_opp], other keys as they are
    ball_pos  # [B, 2] true ball position
    team_pos  # [B, N, 2] true positions of the team's players, in shirt order
    opp_pos   # [B, N_opp, 2] true positions of the opponents
    returns   # a new dict; the arrays of the untouched keys are shared with `obs`
    """
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 0:
        raise ValueError(f"k must be an integer >= 0, got {k!r}")
    n = team_pos.shape[1]
    ball = ball_pos[:, None, :]  # [B, 1, 2]
    team_dist = np.linalg.norm(team_pos - ball, axis=-1)  # [B, N]
    opp_dist = np.linalg.norm(opp_pos - ball, axis=-1)  # [B, N_opp]
    dist = np.concatenate(
        [
            team_dist[:, others_index(n)],  # [B, N, N - 1]
            np.broadcast_to(opp_dist[:, None, :], (*team_dist.shape, opp_dist.shape[1])),
        ],
        axis=-1,
    )  # [B, N, N - 1 + N_opp]
    order = np.argsort(dist, axis=-1, kind="stable")
    keep = np.zeros(dist.shape, dtype=bool)
    np.put_along_axis(keep, order[..., :k], True, axis=-1)
    keep_team, keep_opp = keep[..., : n - 1], keep[..., n - 1 :]
    out = dict(obs)
    for features, mask, kept in (
        (TEAMMATES, TEAMMATES_MASK, keep_team),
        (OPPONENTS, OPPONENTS_MASK, keep_opp),
    ):
        out[mask] = obs[mask] * kept.astype(obs[mask].dtype)
        out[features] = obs[features] * kept[..., None].astype(obs[features].dtype)
    return out


def positions_from_global(
    glob: GlobalState,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """True positions `(ball [B, 2], team [B, N, 2], opponents [B, N_opp, 2])` in the team's
    canonical frame, from its global state (x/50 and y/35 in the first two features)."""
    scale = np.array([LENGTH_SCALE, WIDTH_SCALE])
    return (
        glob[G_BALL][..., :2] * scale,
        glob[G_TEAM][..., :2] * scale,
        glob[G_OPPONENTS][..., :2] * scale,
    )


def _nearest_filter(obs: Observation, glob: GlobalState, *, k: int) -> Observation:
    ball, team, opponents = positions_from_global(glob)
    return keep_nearest_to_ball(obs, ball_pos=ball, team_pos=team, opp_pos=opponents, k=k)


def nearest_to_ball(k: int) -> ObservationFilter:
    """The filter that keeps the `k` other players nearest the ball visible (picklable)."""
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        raise ValueError(f"k must be an integer >= 0, got {k!r}")
    return functools.partial(_nearest_filter, k=k)
