"""The tournament's figures: the outcome matrix as a heatmap (paper Table 2) and wins, draws
and losses per team against each opponent as stacked bars (paper Fig. 7).

Figures are drawn with matplotlib's object API (`Figure`, Agg), so no pyplot state or
display is involved; each function writes a PNG of a size its `*_pixels` function states.
"""

from __future__ import annotations

from pathlib import Path
from typing import Final

import numpy as np
from matplotlib.figure import Figure

from mappo.evaluation.analysis.tables import outcome_matrix, wdl_rows
from mappo.evaluation.tournament import TournamentResult

DPI: Final = 100
CELL_INCHES: Final = 1.1  # one cell of the outcome matrix
MATRIX_LEFT, MATRIX_BOTTOM, MATRIX_TOP = 1.6, 1.0, 0.6  # inches: labels and title
COLOUR_BAR_GAP, COLOUR_BAR_WIDTH, COLOUR_BAR_LABELS = 0.15, 0.2, 0.65  # inches
BAR_PANEL_INCHES: Final = (1.0, 0.45, 3.4)  # a panel: base width, width per opponent, height
BAR_MARGIN_INCHES: Final = (0.7, 0.1, 0.7, 0.6)  # left (axis labels), right, bottom, top (legend)
WDL_COLOURS: Final = ("#2e8b3e", "#b0b0b0", "#c8372d")  # win, draw, loss


def matrix_pixels(teams: int) -> tuple[int, int]:
    """(width, height) of `plot_outcome_matrix`'s image for `teams` teams."""
    cells = CELL_INCHES * teams
    width = MATRIX_LEFT + cells + COLOUR_BAR_GAP + COLOUR_BAR_WIDTH + COLOUR_BAR_LABELS
    return round(width * DPI), round((MATRIX_BOTTOM + cells + MATRIX_TOP) * DPI)


def plot_outcome_matrix(result: TournamentResult, path: str | Path) -> Path:
    """Mean outcome of the row team against the column team, 0 (red) to 1 (green), with the
    value in each cell; the diagonal (not played) is blank."""
    mean, _, games = outcome_matrix(result)
    labels = result.labels
    width, height = matrix_pixels(len(labels))
    fig_w, fig_h = width / DPI, height / DPI
    fig = Figure(figsize=(fig_w, fig_h), dpi=DPI)
    cells = CELL_INCHES * len(labels)
    ax = fig.add_axes((MATRIX_LEFT / fig_w, MATRIX_BOTTOM / fig_h, cells / fig_w, cells / fig_h))
    bar_left = (MATRIX_LEFT + cells + COLOUR_BAR_GAP) / fig_w
    bar = fig.add_axes((bar_left, MATRIX_BOTTOM / fig_h, COLOUR_BAR_WIDTH / fig_w, cells / fig_h))
    image = ax.imshow(np.ma.masked_invalid(mean), cmap="RdYlGn", vmin=0.0, vmax=1.0)
    ax.set_facecolor("#e8e8e8")
    ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right")
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xlabel("opponent")
    ax.set_ylabel("team")
    for i in range(len(labels)):
        for j in range(len(labels)):
            if i != j:
                ax.text(j, i, f"{mean[i, j]:.2f}", ha="center", va="center", fontsize=10)
    fig.colorbar(image, cax=bar, label="mean outcome")
    played = sorted({int(g) for g in games[~np.eye(len(labels), dtype=bool)]})
    ax.set_title(f"mean outcome, {'/'.join(map(str, played))} games per pairing", fontsize=10)
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    return path


def wdl_pixels(teams: int) -> tuple[int, int]:
    """(width, height) of `plot_wdl`'s image for `teams` teams."""
    base, per_opponent, height = BAR_PANEL_INCHES
    width = teams * (base + per_opponent * (teams - 1)) + BAR_MARGIN_INCHES[0]
    return round(width * DPI), round(height * DPI)


def plot_wdl(result: TournamentResult, path: str | Path) -> Path:
    """One panel per team: a bar per opponent, its share of wins, draws and losses stacked."""
    rows = wdl_rows(result)
    labels = result.labels
    width, height = wdl_pixels(len(labels))
    fig_w, fig_h = width / DPI, height / DPI
    fig = Figure(figsize=(fig_w, fig_h), dpi=DPI)
    left, right, bottom, top = BAR_MARGIN_INCHES
    fig.subplots_adjust(
        left=left / fig_w, right=1 - right / fig_w, bottom=bottom / fig_h, top=1 - top / fig_h
    )
    axes = fig.subplots(1, len(labels), sharey=True, squeeze=False)[0]
    for ax, team in zip(axes, labels, strict=True):
        mine = [row for row in rows if row[0] == team]
        opponents = [row[1] for row in mine]
        shares = np.array([row[3:6] for row in mine], dtype=float) / np.array(
            [[row[2]] for row in mine]
        )  # [opponents, 3]: wins, draws, losses
        stacked = np.zeros(len(mine))  # [opponents]: the top of the bars so far
        for k, (name, colour) in enumerate(zip(("win", "draw", "loss"), WDL_COLOURS, strict=True)):
            ax.bar(opponents, shares[:, k], bottom=stacked, color=colour, label=name, width=0.7)
            stacked += shares[:, k]
        ax.set_title(team, fontsize=10)
        ax.set_ylim(0, 1)
        # labels end at their bar (anchored right), so long ones reach down, not sideways
        ax.set_xticks(range(len(opponents)), opponents, rotation=30, ha="right", fontsize=8)
        for tick in ax.get_xticklabels():
            tick.set_rotation_mode("anchor")
    axes[0].set_ylabel("share of games")
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="upper center", ncol=3, frameon=False, fontsize=9)
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    return path
