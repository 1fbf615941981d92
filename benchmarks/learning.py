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

from mappo.evaluation.curves import curve, plot_curves, write_csv
from mappo.logs import metrics as M
from mappo.logs.history import ITERATION_KEY, SECONDS_KEY, read_history

TARGETS: dict[str, dict[str, float]] = {  # preset -> bot -> score to reach (issue 13)
    "laptop_1v1": {"naive": 0.85},
    "laptop_2v2": {"naive": 0.9, "teamwork": 0.8},
    "laptop_11v11": {"naive": 0.95, "teamwork": 0.85, "init": 0.65},
    # the paper's method (issue 22): the 3-hour goal of the 11v11 team, and the 2v2 team's
    "laptop_paper_11v11": {"naive": 0.97, "teamwork": 0.9},
    "laptop_paper_2v2": {"naive": 0.9, "teamwork": 0.8},
}
# the evaluation opponents reported where a run has them: the bots (chaser: the rule of the
# server's naive team, which laptop_rcss_2v2 evaluates against in football_env), `init` (the
# team an `init_from=` run started from, `run.eval_opponents`) and the RoboCup server's naive
# team
TEAMS = ("random", "naive", "teamwork", "chaser", "init", "rcss_naive")
BEATEN = 0.5  # a score above this beats the team


@dataclass(frozen=True)
class SeedReport:
    run: Path
    minutes: float  # the run's wall clock at its last logged row
    updates: int
    teams: tuple[str, ...]  # the `TEAMS` its evaluations played
    first_beaten: dict[str, float | None]  # team -> minutes, None: never
    first_target: dict[str, float | None]
    best: dict[str, float]  # team -> best in-training evaluation score
    final: dict[str, tuple[float, float]]  # team -> (score, s.e.) of eval.csv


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
    scores = {team: M.eval_metric(team, "score") for team in TEAMS}
    teams = tuple(t for t in TEAMS if any(scores[t] in row for row in rows))
    return SeedReport(
        run=run,
        minutes=float(rows[-1][SECONDS_KEY]) / 60.0 if rows else 0.0,
        updates=int(rows[-1][ITERATION_KEY]) if rows else 0,
        teams=teams,
        first_beaten={t: first_minutes(rows, scores[t], BEATEN, strict=True) for t in teams},
        first_target={
            t: first_minutes(rows, scores[t], v, strict=False)
            for t, v in targets.items()
            if t in teams
        },
        best={t: max(r[scores[t]] for r in rows if scores[t] in r) for t in teams},
        final=final,
    )


def minutes_text(value: float | None) -> str:
    return "never" if value is None else f"{value:.1f}"


def target_text(seed: SeedReport, team: str) -> str:
    """When `seed` first reached its target against `team`, or its best score if never."""
    reached = seed.first_target.get(team)
    best = "" if reached is not None else f" (best {seed.best.get(team, math.nan):.2f})"
    return minutes_text(reached) + best


def format_report(preset: str, seeds: Sequence[SeedReport]) -> str:
    teams = [t for t in TEAMS if any(t in s.teams for s in seeds)]
    targets = {t: v for t, v in TARGETS.get(preset, {}).items() if t in teams}
    head = ["run", "minutes", "updates"]
    head += [f"beat {t} (min)" for t in teams]
    head += [f"{t} ≥ {v:g} (min)" for t, v in targets.items()]
    head += [f"final {t}" for t in teams]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in seeds:
        cells = [s.run.name, f"{s.minutes:.1f}", str(s.updates)]
        cells += [minutes_text(s.first_beaten.get(t)) for t in teams]
        cells += [target_text(s, t) for t in targets]
        cells += [
            f"{s.final[t][0]:.3f} ± {s.final[t][1]:.3f}" if t in s.final else "-" for t in teams
        ]
        lines.append("| " + " | ".join(cells) + " |")
    reached = {t: [s.first_target.get(t) for s in seeds] for t in targets}
    summary = [
        f"{t} ≥ {targets[t]:g}: {sum(m is not None for m in ms)} of {len(ms)} seeds"
        + (
            f", first at {min(m for m in ms if m is not None):.1f} min"
            if any(m is not None for m in ms)
            else ""
        )
        for t, ms in reached.items()
    ]
    finals = [
        f"{t} {sum(s.final[t][0] for s in seeds) / len(seeds):.3f}"
        for t in teams
        if all(t in s.final for s in seeds)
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
    played = {t for s in seeds for t in s.teams}
    curves = [
        curve(args.preset, histories, metric=M.eval_metric(team, "score"), x="hours")
        for team in TEAMS
        if team in played and team != "random"
    ]
    figure = plot_curves(curves, x="hours", path=args.out / f"learning_{args.preset}.png")
    table = write_csv(curves, figure.with_suffix(".csv"))
    print(f"\nwrote {figure} and {table}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
