"""Tiny `python -m mappo.train` runs for the end-to-end tests: 1v1 against random, one local
worker of 4 games, 50-step episodes, 4 evaluation games per opponent."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from subprocesses import run_guarded

EPISODE = 50  # steps per episode of the tiny runs
TINY = (
    "experiment=smoke",
    "system=local",  # RayRunner has its own tests (test_distributed.py); these stay in-process
    "rollout.num_workers=1",
    "rollout.games_per_worker=4",
    f"rollout.fragment_length={EPISODE}",
    f"env.episode_length={EPISODE}",
    "run.eval_games=4",
)
OPPONENTS = ["random", "naive", "teamwork"]


def run_train(
    cwd: Path, *overrides: str, flags: tuple[str, ...] = (), check: bool = True
) -> subprocess.CompletedProcess[str]:
    """`python -m mappo.train` on the tiny settings in `cwd`; `check`: it must succeed."""
    cwd.mkdir(parents=True, exist_ok=True)
    done = run_guarded(
        [sys.executable, "-m", "mappo.train", *flags, *TINY, *overrides],
        cwd=cwd,
        env={**os.environ, "WANDB_MODE": "offline", "WANDB_SILENT": "true"},
    )
    if check:
        assert done.returncode == 0, done.stderr[-3000:]
    return done
