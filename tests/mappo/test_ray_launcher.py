"""A Hydra multirun through hydra-ray-launcher (the `cluster` extra): `hydra/launcher=ray`
runs each job as a Ray task on a Ray instance the launcher starts, and every job still
trains, checkpoints and evaluates into its own folder of the sweep."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest
from subprocesses import run_guarded

from mappo.loop.checkpoint import load_checkpoint


def _launcher_installed() -> bool:
    # find_spec of a submodule raises when the `hydra_plugins` namespace itself is missing.
    try:
        return importlib.util.find_spec("hydra_plugins.hydra_ray_launcher") is not None
    except ModuleNotFoundError:
        return False


pytestmark = pytest.mark.skipif(
    not _launcher_installed(),
    reason="hydra-ray-launcher is not installed (pip install -e '.[cluster]')",
)

EPISODE = 50  # steps per episode of the tiny runs
TINY = (
    "experiment=smoke",
    "system=ray_local",  # each job's Ray system joins the launcher's Ray
    "iterations=2",
    "rollout.games_per_worker=4",
    f"rollout.fragment_length={EPISODE}",
    f"env.episode_length={EPISODE}",
    "run.eval_games=4",
    "logger=disabled",
)
LAUNCHER = (
    "hydra/launcher=ray",
    # a Ray of the sweep's own, even when another cluster runs on this machine (Ray would
    # join the newest one, which refuses num_cpus)
    "hydra.launcher.ray.init.address=local",
    "+hydra.launcher.ray.init.num_cpus=2",  # one job task per CPU of this 2-core machine
    "+hydra.launcher.ray.init.include_dashboard=false",
)


def run_sweep(tmp_path, *overrides: str) -> tuple[subprocess.CompletedProcess, Path]:
    """`python -m mappo.train -m <launcher> <overrides> seed=0,1` in `tmp_path`; it must pass."""
    sweep = tmp_path / "sweep"
    command = [sys.executable, "-m", "mappo.train", "-m", *LAUNCHER, *overrides, "seed=0,1"]
    done = run_guarded(
        [*command, f"hydra.sweep.dir={sweep}"],
        cwd=tmp_path,
        env={**os.environ, "WANDB_MODE": "disabled", "WANDB_SILENT": "true"},
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return done, sweep


def test_a_sweep_of_ray_system_jobs_trains_each_into_its_folder_taking_turns(tmp_path):
    """Every job of the sweep trains, checkpoints and evaluates into its own folder. Each
    job's Ray system joins the launcher's Ray, and its actors want the whole 2-CPU cluster:
    each job reserves them at once (a placement group), so the second waits for the first
    instead of both deadlocking. (A `system=local` job is a plain function in its Ray task,
    the simpler case of the same launch.)"""
    done, sweep = run_sweep(tmp_path, *TINY)
    assert "Ray Launcher is launching 2 jobs" in done.stdout + done.stderr
    assert sorted(p.name for p in sweep.iterdir()) == ["0", "1", "multirun.yaml"]
    for seed in (0, 1):
        job = sweep / str(seed)
        assert load_checkpoint(job / "checkpoints")["iteration"] == 2
        assert (job / "eval.csv").is_file()
        assert f"seed: {seed}\n" in (job / ".hydra" / "config.yaml").read_text()
        log = (job / "train.log").read_text()
        assert f"writing to {job}" in log
        assert "using the Ray instance already initialised" in log
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep"]  # nothing else in cwd
