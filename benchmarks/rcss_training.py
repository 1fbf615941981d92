"""Training speed on the RoboCup server: learned agent-steps per second of `mappo.train` runs
on rcssserver 19, the README's first command against the `rcss_2v2_polyak` preset.

    python benchmarks/rcss_training.py                  # about 6 minutes, rcssserver on PATH
    python benchmarks/rcss_training.py --runs "4 games=experiment=rcss_2v2_polyak \\
        rollout.games_per_worker=4:20"           # label=overrides:iterations

Each run is `python -m mappo.train <overrides> iterations=N run.eval_every=0
run.eval_opponents=[] logger=disabled` (no evaluation at all) in a fresh output folder
(removed afterwards unless `--keep`). The rate is over the run's own clock (`seconds` in
metrics.jsonl) from the end of its first update to the end of its last, so the servers'
start and the first fragment are left out:

- learned: agent-steps the learner trained on (the learning team's players) per second;
- collect / learn: the mean seconds per update of the rollout worker's fragment and of the
  learner's update (`train/worker_fragment_seconds`, `train/update_seconds`);
- × first: the rate against the first run's.

The issue that set the goal (issue 11) measured 13-15 learned agent-steps/s for the first
command; the goal is 10x that at 2v2 on a 2-core machine. Timings are wall clock and share
the machine with the servers: on a loaded machine every figure is a lower bound.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from mappo.logs import metrics as M

# label=overrides:iterations; the first is the reference of the "x first" column
DEFAULT_RUNS = (  # the label ends at the first "="
    "env:rcss_2v2, 1 game, paper network, 5 epochs=env=rcss_2v2 rollout.games_per_worker=1:3",
    "rcss_2v2_polyak: 8 games, laptop network, 2 epochs, hybrid=experiment=rcss_2v2_polyak:20",
)
GOAL_FACTOR = 10.0
ISSUE_RATE = (13.0, 15.0)  # learned agent-steps/s of the README command in issue 11


@dataclass(frozen=True)
class Run:
    label: str
    overrides: tuple[str, ...]
    iterations: int


@dataclass(frozen=True)
class Timing:
    updates: int  # updates inside the timed window
    seconds: float
    learned_per_s: float
    collect_s: float
    learn_s: float


def parse_run(text: str) -> Run:
    """`label=override override ...:iterations` -> Run."""
    label, sep, rest = text.partition("=")
    overrides, colon, iterations = rest.rpartition(":")
    if not sep or not colon or not label.strip() or not iterations.isdigit():
        raise SystemExit(f"rcss_training: --runs entry {text!r} is not label=overrides:N")
    if int(iterations) < 2:
        raise SystemExit(f"rcss_training: {text!r}: at least 2 iterations (one is not timed)")
    return Run(label.strip(), tuple(overrides.split()), int(iterations))


def timing(rows: list[dict[str, float]]) -> Timing:
    """The rate from the end of the first update to the end of the last."""
    rows = [r for r in rows if M.AGENT_STEPS in r]
    if len(rows) < 2:
        raise SystemExit("rcss_training: a run logged fewer than 2 updates")
    first, last = rows[0], rows[-1]
    seconds = last["seconds"] - first["seconds"]
    timed = rows[1:]
    return Timing(
        updates=len(timed),
        seconds=seconds,
        learned_per_s=(last[M.AGENT_STEPS] - first[M.AGENT_STEPS]) / seconds,
        collect_s=sum(r[M.WORKER_SECONDS] for r in timed) / len(timed),
        learn_s=sum(r[M.UPDATE_SECONDS] for r in timed) / len(timed),
    )


def train(run: Run, out: Path) -> Timing:
    command = [
        sys.executable,
        "-m",
        "mappo.train",
        *run.overrides,
        f"iterations={run.iterations}",
        "run.eval_every=0",
        "run.eval_opponents=[]",  # no final evaluation either
        "logger=disabled",
        f"hydra.run.dir={out}",
    ]
    print("$", " ".join(command[1:]), flush=True)
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-1:]
        raise SystemExit(f"rcss_training: {run.label} failed: {' '.join(tail)}")
    lines = (out / "metrics.jsonl").read_text().splitlines()
    return timing([json.loads(line) for line in lines])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", nargs="+", default=list(DEFAULT_RUNS),
                        help="label=overrides:iterations")  # fmt: skip
    parser.add_argument("--keep", type=Path, help="keep the runs' folders under this one")
    args = parser.parse_args(argv)
    if shutil.which("rcssserver") is None:
        raise SystemExit("rcss_training: rcssserver is not on PATH (see README: RoboCup)")
    runs = [parse_run(text) for text in args.runs]
    root = args.keep or Path(tempfile.mkdtemp(prefix="rcss_training_"))
    load = os.getloadavg()[0]
    results = []
    try:
        for i, run in enumerate(runs):
            results.append(train(run, root / f"run{i}"))
    finally:
        if args.keep is None:
            shutil.rmtree(root, ignore_errors=True)
    print(f"\nload average {load:.1f} before, {os.getloadavg()[0]:.1f} after; {time.ctime()}\n")
    print("| run | updates timed | seconds | learned agent-steps/s | collect s/update "
          "| learn s/update | × first |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|")
    for run, t in zip(runs, results, strict=True):
        ratio = t.learned_per_s / results[0].learned_per_s
        print(f"| {run.label} | {t.updates} | {t.seconds:.0f} | {t.learned_per_s:,.0f} "
              f"| {t.collect_s:.2f} | {t.learn_s:.2f} | {ratio:.1f}× |")  # fmt: skip
    low, high = ISSUE_RATE
    best = max(t.learned_per_s for t in results)
    goal = f"{GOAL_FACTOR * low:g}-{GOAL_FACTOR * high:g}"
    print(f"\nissue 11: the README command learned {low:g}-{high:g} agent-steps/s; the goal is "
          f"{GOAL_FACTOR:g}x ({goal}); the fastest run here: {best:,.0f} "
          f"({best / high:.1f}-{best / low:.1f}x the issue's figure)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
