"""Training curves from runs' logs (the paper's Fig. 6): one line per label, the mean over its
runs (seeds) with a band of one standard error.

    python -m mappo.train -m experiment=paper_polyak,ablation_self_play,ablation_feedforward \\
        seed=0,1,2 hydra.sweep.dir=multirun/fig6
    python -m mappo.evaluation.curves full=multirun/fig6/0,multirun/fig6/1,multirun/fig6/2 \\
        self_play=multirun/fig6/3,multirun/fig6/4,multirun/fig6/5 \\
        feedforward=multirun/fig6/6,multirun/fig6/7,multirun/fig6/8 \\
        --metric eval/naive/score eval/teamwork/score --x agent_steps --out fig6.png

A run is a training output folder (its `metrics.jsonl`, or else its offline wandb run) or a
`metrics.jsonl` file. Runs of one label are lined up by iteration: a point is drawn where
every run of the label logged the metric (evaluations every `run.eval_every` iterations), at
the runs' mean x. Writes the figure and a CSV (`--out` with `.csv`) of what it drew.
"""

from __future__ import annotations

import argparse
import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
from matplotlib.figure import Figure

from mappo.logs import metrics as M
from mappo.logs.history import ITERATION_KEY, SECONDS_KEY, HistoryError, read_history

X_AXES: Final = {  # --x choice -> (how to read it from a row, axis label)
    "iteration": (ITERATION_KEY, "learner iterations"),
    "agent_steps": (M.AGENT_STEPS, "agent-steps trained on"),
    "hours": (SECONDS_KEY, "hours"),
}
CSV_COLUMNS: Final = ("label", "metric", "iteration", "x", "mean", "stderr", "runs")


@dataclass(frozen=True)
class Curve:
    """One label's curve of one metric: points [K] where all of its runs have a value."""

    label: str
    metric: str
    iterations: np.ndarray  # [K] int
    x: np.ndarray  # [K] the runs' mean x at each iteration
    mean: np.ndarray  # [K]
    stderr: np.ndarray  # [K]; nan with one run
    runs: int


def series(rows: Sequence[Mapping[str, Any]], *, metric: str, x: str) -> dict[int, tuple]:
    """{iteration: (x, value)} of one run, the last row of an iteration winning. An
    evaluation's metrics (`eval/*`) are placed at the update it measured (`eval/iteration`,
    its `eval/seconds`; a Ray run logs them in the row of a later update); rows without the
    metric are skipped; x "hours" reads seconds."""
    key = X_AXES[x][0]
    at_update = {  # x of each update, for an evaluation of it logged in a later row
        int(row[ITERATION_KEY]): row[key]
        for row in rows
        if row.get(ITERATION_KEY) is not None and row.get(key) is not None
    }
    points: dict[int, tuple] = {}
    for row in rows:
        value, at, iteration = row.get(metric), row.get(key), row.get(ITERATION_KEY)
        if metric.startswith("eval/") and row.get(M.EVAL_ITERATION) is not None:
            iteration = int(row[M.EVAL_ITERATION])
            seconds = row.get(M.EVAL_SECONDS)
            at = seconds if key == SECONDS_KEY and seconds is not None else at_update.get(iteration)
        if value is None or at is None or iteration is None:
            continue
        points[int(iteration)] = (float(at) / (3600.0 if x == "hours" else 1.0), float(value))
    return points


def curve(label: str, runs: Sequence[Sequence[Mapping]], *, metric: str, x: str) -> Curve:
    """The mean and standard error over `runs` at the iterations all of them logged."""
    per_run = [series(rows, metric=metric, x=x) for rows in runs]
    common = sorted(set.intersection(*(set(points) for points in per_run))) if per_run else []
    n = len(per_run)
    xs = np.array([[points[i][0] for points in per_run] for i in common]).reshape(len(common), n)
    ys = np.array([[points[i][1] for points in per_run] for i in common]).reshape(len(common), n)
    stderr = ys.std(axis=1, ddof=1) / math.sqrt(n) if n > 1 else np.full(len(common), np.nan)
    return Curve(
        label=label,
        metric=metric,
        iterations=np.array(common, dtype=int),
        x=xs.mean(axis=1),
        mean=ys.mean(axis=1),
        stderr=stderr,
        runs=n,
    )


def first_above(c: Curve, level: float) -> float | None:
    """The x of `c`'s first point whose mean is above `level` (a score of 0.5: where the
    team first beats that opponent), None when none is."""
    above = np.flatnonzero(c.mean > level)
    return float(c.x[above[0]]) if len(above) else None


def plot_curves(
    curves: Sequence[Curve], *, x: str, path: str | Path, mark: float | None = None
) -> Path:
    """One panel per metric, one line (and standard-error band) per label; with `mark`, a
    dotted line where each curve first passes it (`first_above`)."""
    metrics = list(dict.fromkeys(c.metric for c in curves))
    fig = Figure(figsize=(4.2 * len(metrics), 3.4), dpi=100)
    for k, metric in enumerate(metrics):
        ax = fig.add_subplot(1, len(metrics), k + 1)
        for c in (c for c in curves if c.metric == metric):
            (line,) = ax.plot(c.x, c.mean, label=f"{c.label} ({c.runs})", marker=".")
            if c.runs > 1:
                ax.fill_between(
                    c.x, c.mean - c.stderr, c.mean + c.stderr, color=line.get_color(), alpha=0.2
                )
            passed = first_above(c, mark) if mark is not None else None
            if passed is not None:
                ax.axvline(passed, color=line.get_color(), linestyle=":", linewidth=1)
        ax.set_title(metric, fontsize=10)
        ax.set_xlabel(X_AXES[x][1])
        if metric.endswith("/score"):
            ax.set_ylim(-0.02, 1.02)
            ax.set_ylabel("mean outcome (win 1, draw 0.5)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def write_csv(curves: Sequence[Curve], path: str | Path) -> Path:
    path = Path(path)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for c in curves:
            for i, at, mean, err in zip(c.iterations, c.x, c.mean, c.stderr, strict=True):
                writer.writerow([c.label, c.metric, int(i), at, mean, err, c.runs])
    return path


def parse_group(text: str) -> tuple[str, list[Path]]:
    """`label=run[,run...]`, or a bare run (labelled by its folder name)."""
    label, sep, runs = text.partition("=")
    if not sep:
        return Path(text).name or text, [Path(text)]
    paths = [Path(p) for p in runs.split(",") if p]
    if not label or not paths:
        raise argparse.ArgumentTypeError(f"expected label=run[,run...], got {text!r}")
    return label, paths


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m mappo.evaluation.curves", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("groups", nargs="+", type=parse_group, help="label=run[,run...]")
    parser.add_argument(
        "--metric",
        nargs="+",
        default=[M.eval_metric("naive", "score"), M.eval_metric("teamwork", "score")],
        help="metrics to plot, one panel each (default: score against naive and teamwork)",
    )
    parser.add_argument("--x", choices=sorted(X_AXES), default="iteration")
    parser.add_argument("--out", type=Path, default=Path("curves.png"), help="figure (.png)")
    parser.add_argument(
        "--mark",
        type=float,
        default=None,
        help="draw and print where each curve's mean first passes this (0.5: first beats it)",
    )
    args = parser.parse_args(argv)
    try:
        loaded = [(label, [read_history(p) for p in paths]) for label, paths in args.groups]
    except (HistoryError, OSError) as error:
        parser.exit(2, f"curves: {error}\n")
    curves = [
        curve(label, runs, metric=metric, x=args.x)
        for metric in args.metric
        for label, runs in loaded
    ]
    empty = [f"{c.label}: {c.metric}" for c in curves if len(c.iterations) == 0]
    if len(empty) == len(curves):
        parser.exit(2, f"curves: no run has {', '.join(args.metric)} with x={args.x}\n")
    figure = plot_curves(curves, x=args.x, path=args.out, mark=args.mark)
    table = write_csv(curves, args.out.with_suffix(".csv"))
    for c in curves:
        last = f"{c.mean[-1]:.3f} at {c.x[-1]:g}" if len(c.iterations) else "no points"
        passed = first_above(c, args.mark) if args.mark is not None else None
        first = f", first above {args.mark:g} at {passed:g}" if passed is not None else ""
        print(
            f"{c.label:>16}  {c.metric:<24} {c.runs} run(s), {len(c.iterations)} points, "
            f"{last}{first}"
        )
    if empty:
        print(f"no points for {'; '.join(empty)}")
    print(f"wrote {figure} and {table}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
