"""The trainer on the official RoboCup 2D server (`simulator.name=rcss`): rollout workers own
their servers, learn from server games, evaluate there and stop their servers at the end.
Skipped where `rcssserver` is not on PATH (see README: rcss_bridge)."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import pytest
from subprocesses import run_guarded

from football_env.params import EnvParams
from league import FixedConfig, SchemeConfig, SelfPlayConfig
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.simulator import SimulatorConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.distributed import RayRunner, RaySystemConfig
from mappo.logs import metrics as M
from mappo.loop.checkpoint import load_checkpoint, load_policy
from mappo.loop.local import LocalRunner

pytestmark = pytest.mark.skipif(
    shutil.which("rcssserver") is None, reason="rcssserver is not on PATH"
)

RCSS = SimulatorConfig(name="rcss")
RANDOM = FixedConfig(team="random")
NET = NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8)
PARAMS = EnvParams.for_team_size(1).replace(episode_length=30)  # 30 server cycles


def spec(opponent: SchemeConfig = RANDOM, **rollout) -> ExperimentSpec:
    """1v1 server games of 30 cycles, one game per worker."""
    return ExperimentSpec(
        env=PARAMS,
        network=NET,
        ppo=PPOConfig(epochs=1),
        opponent=opponent,
        rollout=RolloutConfig(games_per_worker=1, fragment_length=30, chunk_length=15, **rollout),
        run=RunConfig(eval_every=2, eval_games=1, eval_opponents=("random",), checkpoint_every=0),
        simulator=RCSS,
    )


def servers() -> int:
    """rcssserver processes started by this test process or its descendants (its Ray
    cluster's actors): read from /proc, so servers of other programs do not count."""
    parents: dict[int, int] = {}
    names: dict[int, str] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:  # the process ended while we looked
            continue
        pid = int(text.split(" ", 1)[0])
        name, rest = text[text.index("(") + 1 : text.rindex(")")], text[text.rindex(")") + 2 :]
        parents[pid], names[pid] = int(rest.split()[1]), name

    def ours(pid: int) -> bool:
        while pid > 1:
            if pid == os.getpid():
                return True
            pid = parents.get(pid, 0)
        return False

    return sum(name == "rcssserver" and ours(pid) for pid, name in names.items())


def test_a_local_run_learns_from_server_games_and_stops_its_servers() -> None:
    before = servers()
    with LocalRunner(spec(), device="cpu") as runner:
        history = runner.run(iterations=2)
        assert servers() == before + 1  # the worker's one game (the evaluation's has stopped)
    assert [m[M.ITERATION] for m in history] == [1.0, 2.0]
    assert history[-1][M.eval_metric("random", "score")] in (0.0, 0.5, 1.0)  # one game
    assert runner.league.games_played() == {"bot_random": 2}  # a 30-cycle episode each
    assert servers() == before


def test_ray_workers_each_own_a_server(ray_cluster) -> None:
    before = servers()
    runner = RayRunner(spec(SelfPlayConfig(), num_workers=2), RaySystemConfig(), device="cpu")
    try:
        history = runner.run(iterations=1)
        assert history[-1][M.ITERATION] == 1.0
        assert servers() == before + 2
    finally:
        runner.close()
    assert servers() == before


def train_on_the_server(tmp_path: Path, *overrides: str) -> Path:
    """`python -m mappo.train` of the smoke preset at 2v2 on the server, in tiny episodes
    (25 cycles, one game, one evaluation game), with `overrides`; its output folder."""
    out = tmp_path / "run"
    command = [
        "env=rcss_2v2",
        "experiment=smoke",
        "system=local",
        "rollout.games_per_worker=1",
        "rollout.fragment_length=25",
        "env.episode_length=25",
        "run.eval_games=1",
        "logger=disabled",
        f"hydra.run.dir={out}",
        *overrides,
    ]
    done = run_guarded(
        [sys.executable, "-m", "mappo.train", *command],
        cwd=tmp_path,
        env={**os.environ, "WANDB_MODE": "disabled"},
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return out


def test_the_trainer_runs_on_the_server_from_the_command_line(tmp_path) -> None:
    out = train_on_the_server(tmp_path, "iterations=1", "run.eval_opponents=[naive]")
    checkpoint = load_checkpoint(out / "checkpoints")
    assert checkpoint["config"]["simulator"]["name"] == "rcss"
    assert checkpoint["config"]["env"]["team_sizes"] == [2, 2]
    assert (out / "eval.csv").is_file()
    assert not (out / "match.mp4").exists()  # no football_env video of a server run
    assert "no match videos" in (out / "train.log").read_text()


def test_hybrid_actions_train_and_evaluate_on_the_server(tmp_path) -> None:
    """`simulator.action_mode=hybrid` (the paper's 11 action values) from the command line:
    the policy's head has 11 outputs, it learns from server games against its Polyak copy
    and is evaluated against the server's naive team."""
    out = train_on_the_server(
        tmp_path,
        "simulator.action_mode=hybrid",
        "opponent=polyak",
        "iterations=2",
        "run.eval_opponents=[rcss_naive]",
    )
    trained = load_policy(out / "checkpoints")
    assert trained.network.action_size == 11
    assert trained.iteration == 2
    assert "rcss_naive" in (out / "eval.csv").read_text()
