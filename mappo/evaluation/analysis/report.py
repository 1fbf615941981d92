"""Every file of a tournament's analysis, written into one folder.

| file                   | holds                                                            |
|------------------------|------------------------------------------------------------------|
| `outcomes.csv`         | the outcome matrix: first row and column the team labels, cell   |
|                        | (row a, column b) the mean outcome of a against b; diagonal empty |
| `outcomes_stderr.csv`  | its standard errors, same layout                                 |
| `outcomes.md`          | Table 2: mean ± s.e. per pairing, with the games behind them      |
| `outcomes.png`         | the matrix as a heatmap                                          |
| `wdl.csv`, `wdl.png`   | Fig. 7: wins, draws and losses of each team against each opponent |
| `team_metrics.csv/.md` | Table 3: every team's metrics against the reference opponent     |
| `metrics.csv`          | the same columns for every (team, opponent) pairing              |
| `positions_<team>.png` | Figs. 8 and 9: where each shirt stands, over all the team's games |

    files = write_report(result, out_dir, reference="naive")   # {name: path}
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Final

from mappo.evaluation.analysis import plots, tables
from mappo.evaluation.analysis.heatmaps import plot_positions, spawn_positions
from mappo.evaluation.tournament import TournamentResult

OUTCOMES_CSV: Final = "outcomes.csv"
OUTCOMES_STDERR_CSV: Final = "outcomes_stderr.csv"
OUTCOMES_MD: Final = "outcomes.md"
OUTCOMES_PNG: Final = "outcomes.png"
WDL_CSV: Final = "wdl.csv"
WDL_PNG: Final = "wdl.png"
TEAM_METRICS_CSV: Final = "team_metrics.csv"
TEAM_METRICS_MD: Final = "team_metrics.md"
METRICS_CSV: Final = "metrics.csv"
POSITIONS_PREFIX: Final = "positions_"


def file_slugs(labels: Sequence[str]) -> dict[str, str]:
    """A file-name-safe, distinct slug per label: "league@3" -> "league_3"; a clash gets the
    team's index appended ("a b", "a_b" -> "a_b", "a_b_1")."""
    slugs: dict[str, str] = {}
    for index, label in enumerate(labels):
        slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", label).strip("._") or "team"
        if slug in slugs.values():
            slug = f"{slug}_{index}"
        slugs[label] = slug
    return slugs


def positions_file(slug: str) -> str:
    return f"{POSITIONS_PREFIX}{slug}.png"


def write_report(result: TournamentResult, out: str | Path, *, reference: str) -> dict[str, Path]:
    """Write every file of the module table into `out` (created); returns {file name: path}."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    labels = result.labels
    mean, stderr, _ = tables.outcome_matrix(result)
    files = [
        tables.write_csv(out / OUTCOMES_CSV, ["", *labels], tables.square_rows(labels, mean)),
        tables.write_csv(
            out / OUTCOMES_STDERR_CSV, ["", *labels], tables.square_rows(labels, stderr)
        ),
        tables.write_csv(out / WDL_CSV, tables.WDL_COLUMNS, tables.wdl_rows(result)),
        tables.write_csv(
            out / TEAM_METRICS_CSV,
            tables.METRIC_COLUMNS,
            tables.metric_rows(result, opponent=reference),
        ),
        tables.write_csv(out / METRICS_CSV, tables.METRIC_COLUMNS, tables.metric_rows(result)),
        plots.plot_outcome_matrix(result, out / OUTCOMES_PNG),
        plots.plot_wdl(result, out / WDL_PNG),
    ]
    (out / OUTCOMES_MD).write_text(tables.outcomes_markdown(result) + "\n")
    (out / TEAM_METRICS_MD).write_text(
        tables.team_metrics_markdown(result, reference=reference) + "\n"
    )
    files += [out / OUTCOMES_MD, out / TEAM_METRICS_MD]
    size = result.params.team_sizes[0]
    for label, slug in file_slugs(labels).items():
        files.append(
            plot_positions(
                result.positions(label),
                params=result.params,
                title=label,
                path=out / positions_file(slug),
                spawn=spawn_positions(result.params, size),
            )
        )
    return {path.name: path for path in files}
