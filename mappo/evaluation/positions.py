"""Where each shirt number stands, counted while games are played: a grid of `CELL` x `CELL`
cells over the pitch (50 x 35 cells on the 100 x 70 pitch) in the team's canonical frame (it
attacks +x), once per player per step, so a cell holds the number of steps a shirt spent
there. `mappo.evaluation.analysis.heatmaps` draws them (paper Figs. 8 and 9).

    counts = PositionCounts(team_size=11, params=params)
    counts.add(pos)                                   # [B, 11, 2] every step
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np

from football_env.params import EnvParams

CELL: Final = 2.0  # pitch units per cell side


def grid_shape(params: EnvParams) -> tuple[int, int]:
    """Cells along x and y: (50, 35) for the 100 x 70 pitch."""
    return math.ceil(params.pitch_length / CELL), math.ceil(params.pitch_width / CELL)


def position_counts(
    *, pos: np.ndarray, half_length: float, half_width: float, shape: tuple[int, int]
) -> np.ndarray:
    """Counts [N, nx, ny] of the players' positions pos [B, N, 2] on the grid `shape` over
    [-half_length, half_length] x [-half_width, half_width] (the edges fall in the end cells)."""
    nx, ny = shape
    b, n = pos.shape[:2]
    ix = np.clip(((pos[..., 0] + half_length) / (2 * half_length) * nx).astype(np.int64), 0, nx - 1)
    iy = np.clip(((pos[..., 1] + half_width) / (2 * half_width) * ny).astype(np.int64), 0, ny - 1)
    shirt = np.broadcast_to(np.arange(n), (b, n))
    flat = (shirt * nx + ix) * ny + iy  # [B, N]
    return np.bincount(flat.ravel(), minlength=n * nx * ny).reshape(n, nx, ny)


class PositionCounts:
    """Position counts of one team's shirts, added up over steps and games."""

    def __init__(self, *, team_size: int, params: EnvParams) -> None:
        self.params = params
        self.shape = grid_shape(params)
        self.counts = np.zeros((team_size, *self.shape), dtype=np.int64)  # [N, nx, ny]

    def add(self, pos: np.ndarray) -> None:
        """One step's positions [B, N, 2], canonical frame."""
        self.counts += position_counts(
            pos=pos,
            half_length=self.params.half_length,
            half_width=self.params.half_width,
            shape=self.shape,
        )
