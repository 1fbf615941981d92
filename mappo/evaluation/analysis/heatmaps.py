"""Where each shirt number stands (paper Figs. 8 and 9): the figure of the position counts.

Positions are counted while games are played (`mappo.evaluation.positions`: steps per cell of
a 2 x 2 grid, each team in its canonical frame, attacking +x, to the right of the figure). The
figure has one panel per shirt with the share of that shirt's steps per cell (each panel on its
own colour scale, brightest where the shirt is most often); its kick-off spot is marked when
spawns follow the 11-a-side formation (smaller teams and `spawn=random` spawn anywhere in their
own half).

    counts = PositionCounts(team_size=11, params=params)   # mappo.evaluation.positions
    counts.add(pos)                                   # [B, 11, 2] every step
    plot_positions(counts.counts, params=params, title="teamwork", path="positions.png")
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Final

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import PowerNorm
from matplotlib.figure import Figure

from football_env.params import FORMATION_11, EnvParams

COLUMNS: Final = 4  # panels per row
PANEL_INCHES: Final = (3.0, 2.4)  # width, height of one panel
HEADER_INCHES: Final = 0.75  # the figure title, two lines
DPI: Final = 100
GAMMA: Final = 0.5  # colour = share ** GAMMA: the rarely visited cells stay visible


def spawn_positions(params: EnvParams, team_size: int) -> np.ndarray | None:
    """Kick-off spots [N, 2] in the canonical frame (before the spawn noise), or None when
    players spawn anywhere in their half (fewer than 11 players, or `spawn=random`)."""
    if team_size == len(FORMATION_11) and params.spawn == "formation":
        return FORMATION_11.copy()
    return None


def figure_pixels(team_size: int) -> tuple[int, int]:
    """(width, height) in pixels of `plot_positions`' image for a team of `team_size`."""
    columns = min(max(team_size, 2), COLUMNS)  # two at least: room for the title
    rows = math.ceil(team_size / COLUMNS)
    width, height = PANEL_INCHES[0] * columns, PANEL_INCHES[1] * rows + HEADER_INCHES
    return round(width * DPI), round(height * DPI)


def _draw_pitch(ax: Axes, params: EnvParams) -> None:
    hl, hw, goal = params.half_length, params.half_width, params.goal_width / 2
    ax.plot([-hl, hl, hl, -hl, -hl], [-hw, -hw, hw, hw, -hw], color="white", linewidth=0.8)
    ax.plot([0, 0], [-hw, hw], color="white", linewidth=0.8)
    for x in (-hl, hl):
        ax.plot([x, x], [-goal, goal], color="yellow", linewidth=2.5)


def plot_positions(
    counts: np.ndarray,
    *,
    params: EnvParams,
    title: str,
    path: str | Path,
    spawn: np.ndarray | None = None,
) -> Path:
    """One panel per shirt of `counts` [N, nx, ny]: the share of its steps in each cell (each
    panel scaled to its own largest share), the own goal on the left; `spawn` [N, 2] marks
    kick-off spots. Writes a PNG of `figure_pixels(N)` pixels."""
    n = counts.shape[0]
    columns, rows = min(max(n, 2), COLUMNS), math.ceil(n / COLUMNS)
    width, height = figure_pixels(n)
    fig = Figure(figsize=(width / DPI, height / DPI), dpi=DPI)
    top = 1 - HEADER_INCHES / (height / DPI)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=top, wspace=0.08, hspace=0.25)
    totals = counts.reshape(n, -1).sum(axis=1)  # [N]
    share = counts / np.maximum(totals, 1)[:, None, None]  # [N, nx, ny]
    hl, hw = params.half_length, params.half_width
    for shirt in range(rows * columns):
        ax = fig.add_subplot(rows, columns, shirt + 1)
        ax.set_axis_off()
        if shirt >= n:
            continue
        ax.imshow(
            share[shirt].T,
            origin="lower",
            extent=(-hl, hl, -hw, hw),
            cmap="magma",
            norm=PowerNorm(gamma=GAMMA, vmin=0.0, vmax=max(float(share[shirt].max()), 1e-12)),
            interpolation="nearest",
            aspect="equal",
        )
        _draw_pitch(ax, params)
        if spawn is not None:
            ax.plot(*spawn[shirt], marker="x", color="cyan", markersize=7, markeredgewidth=2)
        ax.set_title(f"shirt {shirt + 1}", fontsize=9)  # shirts 1..N, as the viewer shows
    marked = "x: kick-off spot" if spawn is not None else "random kick-off spots"
    fig.suptitle(f"{title}\nsteps per cell, attacking right; {marked}", fontsize=9)
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    return path
