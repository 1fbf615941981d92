"""The tournament's tables: average outcomes (paper Table 2), wins/draws/losses (the numbers of
Fig. 7) and team metrics (Table 3), as arrays, rows, CSV and Markdown.

Outcome matrix: cell (row a, column b) is the mean outcome of team a in its games against
team b (win 1, draw 0.5, loss 0), so (a, b) = 1 - (b, a): every game counts once from each
side. The diagonal is empty, teams do not play themselves (as in the paper's Table 2).
Every mean comes with its standard error over games and the number of games.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np

from football_env.results import summarise
from mappo.evaluation.team_metrics import (
    ABS_ROTATE,
    GAME_METRICS,
    GOALS_AGAINST,
    GOALS_FOR,
    METRIC_TITLES,
    MOVE,
    OUTCOME,
    ROTATE,
    STEP_METRICS,
    Estimate,
    estimate,
)
from mappo.evaluation.tournament import SideRecord, TournamentResult

METRICS: Final = (*GAME_METRICS, *STEP_METRICS)  # the columns of the metric tables
WDL_COLUMNS: Final = ("team", "opponent", "games", "wins", "draws", "losses")
STDERR_SUFFIX: Final = "_stderr"
METRIC_COLUMNS: Final = (
    "team",
    "opponent",
    "games",
    *(name for metric in METRICS for name in (metric, metric + STDERR_SUFFIX)),
)
_DECIMALS = {OUTCOME: 3, MOVE: 3, ROTATE: 3, ABS_ROTATE: 3, GOALS_FOR: 2, GOALS_AGAINST: 2}
DISTANCE_DECIMALS: Final = 2  # the distance metrics
EMPTY: Final = "—"  # a cell with no value (the diagonal; a metric undefined for the team)


def outcome_matrix(result: TournamentResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mean, stderr, games), each [T, T] in `result.labels` order; the diagonal is nan (0
    games)."""
    t = len(result.labels)
    mean, stderr = np.full((t, t), np.nan), np.full((t, t), np.nan)
    games = np.zeros((t, t), dtype=np.int64)
    for i, team in enumerate(result.labels):
        for j, opponent in enumerate(result.labels):
            if i != j:
                summary = summarise(result.record(team, opponent).goals)
                mean[i, j], stderr[i, j] = summary.mean_outcome, summary.outcome_stderr
                games[i, j] = summary.games
    return mean, stderr, games


def metric_estimates(record: SideRecord) -> dict[str, Estimate]:
    """Every metric of `METRICS` of one team against one opponent."""
    per_game = {
        OUTCOME: record.outcomes,
        GOALS_FOR: record.goals[:, 0],
        GOALS_AGAINST: record.goals[:, 1],
        **{metric: record.metrics[:, k] for k, metric in enumerate(STEP_METRICS)},
    }
    return {metric: estimate(per_game[metric]) for metric in METRICS}


def wdl_rows(result: TournamentResult) -> list[list[Any]]:
    """`WDL_COLUMNS` rows, one per (team, opponent) in label order."""
    rows = []
    for team in result.labels:
        for opponent in result.opponents(team):
            s = summarise(result.record(team, opponent).goals)
            rows.append([team, opponent, s.games, s.wins, s.draws, s.losses])
    return rows


def metric_rows(result: TournamentResult, *, opponent: str | None = None) -> list[list[Any]]:
    """`METRIC_COLUMNS` rows of every ordered pairing, or of every team against `opponent`."""
    rows = []
    for team in result.labels:
        for other in result.opponents(team):
            if opponent is not None and other != opponent:
                continue
            estimates = metric_estimates(result.record(team, other))
            values = [v for m in METRICS for v in (estimates[m].mean, estimates[m].stderr)]
            rows.append([team, other, estimates[OUTCOME].games, *values])
    return rows


def write_csv(path: str | Path, header: Sequence[Any], rows: Sequence[Sequence[Any]]) -> Path:
    """A CSV file; nan cells are written empty."""
    path = Path(path)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows([[_csv_cell(v) for v in row] for row in rows])
    return path


def square_rows(labels: Sequence[str], values: np.ndarray) -> list[list[Any]]:
    """Rows of a square table: the row's label, then one value per column label."""
    return [[label, *values[i]] for i, label in enumerate(labels)]


def _csv_cell(value: Any) -> Any:
    if isinstance(value, float | np.floating) and math.isnan(value):
        return ""
    return value


def format_estimate(value: Estimate, decimals: int) -> str:
    """ "0.880 ± 0.012"; the mean alone without a standard error; `EMPTY` without a mean."""
    if math.isnan(value.mean):
        return EMPTY
    if math.isnan(value.stderr):
        return f"{value.mean:.{decimals}f}"
    return f"{value.mean:.{decimals}f} ± {value.stderr:.{decimals}f}"


def outcomes_markdown(result: TournamentResult) -> str:
    """Table 2: mean outcome ± s.e. of each row team against each column team, and its mean
    over opponents."""
    mean, stderr, games = outcome_matrix(result)
    labels = result.labels
    lines = [
        "| team \\ opponent | " + " | ".join(labels) + " | mean |",
        "|---|" + "---:|" * (len(labels) + 1),
    ]
    for i, team in enumerate(labels):
        cells = [
            EMPTY if i == j else format_estimate(Estimate(mean[i, j], stderr[i, j], 0), 3)
            for j in range(len(labels))
        ]
        lines.append(f"| {team} | " + " | ".join(cells) + f" | {np.nanmean(mean[i]):.3f} |")
    counts = sorted({int(g) for g in games[~np.eye(len(labels), dtype=bool)]})
    lines += [
        "",
        f"Mean outcome of the row team against the column team (win 1, draw 0.5, loss 0) ± "
        f"standard error over {' / '.join(map(str, counts))} games per pairing, "
        f"{result.params.team_sizes[0]}v{result.params.team_sizes[1]}, sides swapped for half "
        "of them; (a, b) = 1 - (b, a). Teams do not play themselves. `mean`: over opponents.",
    ]
    return "\n".join(lines)


def team_metrics_markdown(result: TournamentResult, *, reference: str) -> str:
    """Table 3: one column per team (the reference's opponents), one row per metric."""
    teams = [t for t in result.labels if t != reference]
    estimates = {t: metric_estimates(result.record(t, reference)) for t in teams}
    lines = [
        f"| metric (against {reference}) | " + " | ".join(teams) + " |",
        "|---|" + "---:|" * len(teams),
    ]
    for metric in METRICS:
        decimals = _DECIMALS.get(metric, DISTANCE_DECIMALS)
        cells = [format_estimate(estimates[t][metric], decimals) for t in teams]
        lines.append(f"| {METRIC_TITLES[metric]} | " + " | ".join(cells) + " |")
    games = " / ".join(str(estimates[t][OUTCOME].games) for t in teams)
    p = result.params
    units = "metres" if p.physics == "rcss" else "pitch units"
    lines += [
        "",
        f"Mean over games ± standard error ({games} games against {reference}). A game's "
        f"value is the mean over its steps, in the team's frame (own goal at x = "
        f"-{p.half_length:g}): actions are the mean move and rotate components (rotate > 0 "
        f"turns clockwise) and the mean absolute rotate; distances are {units} (the pitch "
        f"is {p.pitch_length:g} x {p.pitch_width:g}), between teammates the mean over all "
        "pairs, to the own goal from the centre of the goal line; the ball in the "
        "opponents' half is the share of steps it was there.",
    ]
    return "\n".join(lines)
