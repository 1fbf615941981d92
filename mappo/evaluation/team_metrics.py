"""What a team does in its games (paper Table 3), reduced step by step.

Every step of a game gives one value per metric for each team, computed in that team's
canonical frame (it attacks +x, its own goal is centred on (-50, 0)); a game's value is the
mean over its steps (the states the actions were chosen in, kick-off included), and a table
reports the mean over games with its standard error.

| metric                | one step's value                                                 |
|-----------------------|------------------------------------------------------------------|
| `move`                | mean over players of the move action (clipped to [-1, 1] as the  |
|                       | env does; negative runs backwards)                               |
| `rotate`              | mean over players of the rotate action (signed: + turns          |
|                       | clockwise, so a team that turns both ways averages near 0)       |
| `abs_rotate`          | mean over players of the absolute rotate action: how much it turns |
| `ball_distance`       | mean over players of the distance to the ball                    |
| `teammate_distance`   | mean over the N (N - 1) / 2 pairs of teammates of their distance |
|                       | (nan for a team of one)                                          |
| `closest_to_ball`     | distance of the team's player nearest the ball                   |
| `closest_to_own_goal` | distance of the team's player nearest the centre of its own goal |
|                       | line                                                             |
| `ball_forward`        | 1 when the ball is in the opponents' half (x > 0), else 0: the    |
|                       | share of the game the team holds the play in their half          |

Per game (not per step) the tables add `outcome` (win 1, draw 0.5, loss 0), `goals_for` and
`goals_against`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np
from numba import njit

MOVE: Final = "move"
ROTATE: Final = "rotate"
ABS_ROTATE: Final = "abs_rotate"
BALL_DISTANCE: Final = "ball_distance"
TEAMMATE_DISTANCE: Final = "teammate_distance"
CLOSEST_TO_BALL: Final = "closest_to_ball"
CLOSEST_TO_OWN_GOAL: Final = "closest_to_own_goal"
BALL_FORWARD: Final = "ball_forward"
STEP_METRICS: Final = (
    MOVE,
    ROTATE,
    ABS_ROTATE,
    BALL_DISTANCE,
    TEAMMATE_DISTANCE,
    CLOSEST_TO_BALL,
    CLOSEST_TO_OWN_GOAL,
    BALL_FORWARD,
)

OUTCOME: Final = "outcome"
GOALS_FOR: Final = "goals_for"
GOALS_AGAINST: Final = "goals_against"
GAME_METRICS: Final = (OUTCOME, GOALS_FOR, GOALS_AGAINST)

METRIC_TITLES: Final = {
    OUTCOME: "outcome",
    GOALS_FOR: "goals for",
    GOALS_AGAINST: "goals against",
    MOVE: "move action",
    ROTATE: "rotate action",
    ABS_ROTATE: "abs. rotate action",
    BALL_DISTANCE: "distance to ball",
    TEAMMATE_DISTANCE: "distance between teammates",
    CLOSEST_TO_BALL: "closest player to ball",
    CLOSEST_TO_OWN_GOAL: "closest player to own goal",
    BALL_FORWARD: "ball in opponents' half",
}


def distances(*, pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Distance of each player to a point: pos [B, N, 2], target [B, 2] -> [B, N]."""
    return np.hypot(pos[..., 0] - target[:, None, 0], pos[..., 1] - target[:, None, 1])


def mean_distance(*, pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Mean over players of the distance to a point: pos [B, N, 2], target [B, 2] -> [B]."""
    return distances(pos=pos, target=target).mean(axis=1)


def min_distance(*, pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Distance of the nearest player to a point: pos [B, N, 2], target [B, 2] -> [B]."""
    return distances(pos=pos, target=target).min(axis=1)


def mean_pairwise_distance(*, pos: np.ndarray) -> np.ndarray:
    """Mean distance over the N (N - 1) / 2 pairs of players: pos [B, N, 2] -> [B] (nan when
    N = 1)."""
    if pos.shape[1] < 2:
        return np.full(pos.shape[0], np.nan)
    return _mean_pairwise_kernel(np.ascontiguousarray(pos, dtype=np.float64))


@njit(cache=True)
def _mean_pairwise_kernel(pos: np.ndarray) -> np.ndarray:  # pragma: no cover (compiled)
    b, n = pos.shape[0], pos.shape[1]
    out = np.empty(b)
    for g in range(b):
        total = 0.0
        for i in range(n):
            for j in range(i + 1, n):
                total += math.hypot(pos[g, i, 0] - pos[g, j, 0], pos[g, i, 1] - pos[g, j, 1])
        out[g] = total / (n * (n - 1) / 2)
    return out


def action_means(*, actions: np.ndarray) -> np.ndarray:
    """Mean over players of move, rotate and |rotate|: actions [B, N, 2] -> [B, 3]."""
    clipped = np.clip(actions, -1.0, 1.0)
    move, rotate = clipped[..., 0], clipped[..., 1]  # [B, N]
    return np.stack([move.mean(axis=1), rotate.mean(axis=1), np.abs(rotate).mean(axis=1)], -1)


def step_metrics(
    *, pos: np.ndarray, ball: np.ndarray, actions: np.ndarray, own_goal: np.ndarray
) -> np.ndarray:
    """One step's `STEP_METRICS` of a team, [B, 8], in that order.

    pos       # [B, N, 2] the team's players, in its canonical frame
    ball      # [B, 2] the ball, same frame
    actions   # [B, N, 2] what the players chose in this state
    own_goal  # [2] centre of the team's own goal line, same frame
    """
    goal = np.broadcast_to(own_goal, ball.shape)
    return np.column_stack(
        [
            action_means(actions=actions),
            mean_distance(pos=pos, target=ball),
            mean_pairwise_distance(pos=pos),
            min_distance(pos=pos, target=ball),
            min_distance(pos=pos, target=goal),
            (ball[:, 0] > 0.0).astype(np.float64),
        ]
    )


class MetricSums:
    """Running sums of `step_metrics` over the steps of B games."""

    def __init__(self, num_games: int) -> None:
        self.sums = np.zeros((num_games, len(STEP_METRICS)))  # [B, K]
        self.steps = 0

    def add(self, values: np.ndarray) -> None:
        """One step's values [B, K]."""
        self.sums += values
        self.steps += 1

    def game_means(self) -> np.ndarray:
        """Per-game means over the steps added, [B, K] (nan before any step)."""
        if self.steps == 0:
            return np.full_like(self.sums, np.nan)
        return self.sums / self.steps


@dataclass(frozen=True)
class Estimate:
    """A mean over games with its standard error and the number of games behind it."""

    mean: float
    stderr: float  # sample std (ddof 1) / sqrt(games); nan for fewer than two games
    games: int

    @property
    def ci95(self) -> tuple[float, float]:
        """The normal-approximation 95% interval, mean ± 1.96 s.e."""
        return self.mean - 1.96 * self.stderr, self.mean + 1.96 * self.stderr


def estimate(values: np.ndarray) -> Estimate:
    """Mean and standard error of per-game values [G] (nan values propagate)."""
    values = np.asarray(values, dtype=np.float64)
    games = len(values)
    if games == 0:
        return Estimate(float("nan"), float("nan"), 0)
    stderr = float(values.std(ddof=1) / np.sqrt(games)) if games > 1 else float("nan")
    return Estimate(float(values.mean()), stderr, games)
