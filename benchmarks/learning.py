"""Time to win: train a laptop preset on several seeds for its wall-clock budget, then print
when each bot was first beaten and draw the score against wall-clock hours.

    python benchmarks/learning.py laptop_1v1 --seeds 0 1                # train, then report
    python benchmarks/learning.py laptop_2v2 --seeds 0 1 --out DIR      # runs go under DIR
    python benchmarks/learning.py laptop_1v1 --runs RUN RUN             # report finished runs
    python benchmarks/learning.py laptop_1v1 --seeds 0 -- run.max_minutes=5   # Hydra overrides

Each seed is one `python -m mappo.train experiment=<preset> seed=<s>` job, exactly what a
user runs (the preset's `run.max_minutes` ends it; everything counts: collection, learning,
the evaluations every `run.eval_every` updates). `--parallel` jobs run at once (default: one
per core; a laptop preset runs in one process on one torch thread). Times are the runs' own
wall clock (`metrics.jsonl`).

Printed per seed and as the mean over seeds: when the in-training evaluation (`run.eval_games`
games per bot) first scored above 0.5 against each bot ("beaten") and first reached the
preset's target (`TARGETS`, the goals of issue 13), and the final evaluation (`eval.csv`).
The figure and its CSV are `mappo.evaluation.curves` over hours: mean ± s.e. over the seeds,
lined up by update. Tournament numbers for the README come from `python -m mappo.evaluate`
(200+ games per pairing), not from these training-time evaluations."""

from __future__ import annotations

import argparse
import csv
import math
import os
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mappo import metrics as M
from mappo.evaluation.curves import curve, plot_curves, write_csv
from mappo.history import ITERATION_KEY, SECONDS_KEY, read_history

TARGETS: dict[str, dict[str, float]] = {  # preset -> bot -> score to reach (issue 13)
    "laptop_1v1": {"naive": 0.85},
    "laptop_2v2": {"naive": 0.9, "teamwork": 0.8},
    "laptop_11v11": {"naive": 0.95, "teamwork": 0.85},
}
BOTS = ("random", "naive", "teamwork")
BEATEN = 0.5  # a score above this beats the bot


@dataclass(frozen=True)
class SeedReport:
    run: Path
    minutes: float  # the run's wall clock at its last logged row
    updates: int
    first_beaten: dict[str, float | None]  # bot -> minutes, None: never
    first_target: dict[str, float | None]
    best: dict[str, float]  # bot -> best in-training evaluation score
    final: dict[str, tuple[float, float]]  # bot -> (score, s.e.) of eval.csv


def first_minutes(rows: Sequence[Mapping[str, Any]], metric: str, above: float, *, strict: bool):
    """The wall-clock minutes of the first row whose `metric` is above (or at) `above`."""
    for row in rows:
        value = row.get(metric)
        if value is not None and (value > above if strict else value >= above):
            return float(row[SECONDS_KEY]) / 60.0
    return None


def report_seed(run: Path, targets: Mapping[str, float]) -> SeedReport:
    rows = read_history(run)
    final: dict[str, tuple[float, float]] = {}
    table = run / "eval.csv"
    if table.is_file():
        for line in csv.DictReader(table.open()):
            final[line["opponent"]] = (float(line["score"]), float(line["score_stderr"]))
    scores = {bot: M.eval_metric(bot, "score") for bot in BOTS}
    return SeedReport(
        run=run,
        minutes=float(rows[-1][SECONDS_KEY]) / 60.0 if rows else 0.0,
        updates=int(rows[-1][ITERATION_KEY]) if rows else 0,
        first_beaten={b: first_minutes(rows, scores[b], BEATEN, strict=True) for b in BOTS},
        first_target={
            b: first_minutes(rows, scores[b], t, strict=False) for b, t in targets.items()
        },
        best={
            b: max((r[scores[b]] for r in rows if scores[b] in r), default=math.nan) for b in BOTS
        },
        final=final,
    )


def minutes_text(value: float | None) -> str:
    return "never" if value is None else f"{value:.1f}"


def format_report(preset: str, seeds: Sequence[SeedReport]) -> str:
    targets = TARGETS.get(preset, {})
    head = ["run", "minutes", "updates"]
    head += [f"beat {b} (min)" for b in BOTS]
    head += [f"{b} ≥ {t:g} (min)" for b, t in targets.items()]
    head += [f"final {b}" for b in BOTS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in seeds:
        cells = [s.run.name, f"{s.minutes:.1f}", str(s.updates)]
        cells += [minutes_text(s.first_beaten[b]) for b in BOTS]
        cells += [
            minutes_text(s.first_target[b])
            + ("" if s.first_target[b] is not None else f" (best {s.best[b]:.2f})")
            for b in targets
        ]
        cells += [
            f"{s.final[b][0]:.3f} ± {s.final[b][1]:.3f}" if b in s.final else "-" for b in BOTS
        ]
        lines.append("| " + " | ".join(cells) + " |")
    reached = {b: [s.first_target[b] for s in seeds] for b in targets}
    summary = [
        f"{b} ≥ {targets[b]:g}: {sum(t is not None for t in ts)} of {len(ts)} seeds"
        + (
            f", first at {min(t for t in ts if t is not None):.1f} min"
            if any(t is not None for t in ts)
            else ""
        )
        for b, ts in reached.items()
    ]
    finals = [
        f"{b} {sum(s.final[b][0] for s in seeds) / len(seeds):.3f}"
        for b in BOTS
        if all(b in s.final for s in seeds)
    ]
    if summary:
        lines += ["", "Targets: " + "; ".join(summary) + "."]
    if finals:
        lines.append(f"Mean final evaluation over {len(seeds)} seeds: " + ", ".join(finals) + ".")
    return "\n".join(lines)


def train(preset: str, seeds: Sequence[int], out: Path, parallel: int, extra: Sequence[str]):
    """Run the seeds' training jobs, `parallel` at a time; returns their run folders."""
    runs, pending, running = [], list(seeds), []
    while pending or running:
        while pending and len(running) < parallel:
            seed = pending.pop(0)
            run = out / f"{preset}_seed{seed}"
            runs.append(run)
            command = [
                sys.executable,
                "-m",
                "mappo.train",
                f"experiment={preset}",
                f"seed={seed}",
                f"hydra.run.dir={run}",
                *extra,
            ]
            print("$", " ".join(command[1:]), flush=True)
            log = (out / f"{preset}_seed{seed}.log").open("w")
            running.append((subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT), run))
        time.sleep(1.0)
        for job in list(running):
            if job[0].poll() is not None:
                running.remove(job)
                if job[0].returncode != 0:
                    raise SystemExit(
                        f"learning: {job[1]} failed ({job[0].returncode}); see its log"
                    )
    return runs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("preset", help="a conf/experiment preset, e.g. laptop_1v1")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--runs", type=Path, nargs="+", help="finished runs: report only")
    parser.add_argument("--parallel", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=Path("outputs/learning"))
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for every job (after --)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    runs = args.runs or train(args.preset, args.seeds, args.out, args.parallel, args.overrides)
    seeds = [report_seed(run, TARGETS.get(args.preset, {})) for run in runs]
    print(f"\n### {args.preset}: {len(seeds)} seed(s)\n")
    print(format_report(args.preset, seeds))
    histories = [read_history(run) for run in runs]
    curves = [
        curve(args.preset, histories, metric=M.eval_metric(bot, "score"), x="hours")
        for bot in ("naive", "teamwork")
    ]
    figure = plot_curves(curves, x="hours", path=args.out / f"learning_{args.preset}.png")
    table = write_csv(curves, figure.with_suffix(".csv"))
    print(f"\nwrote {figure} and {table}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
