"""`LocalRunner`: a tiny 1v1 run writes checkpoints, evaluates on schedule and resumes."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import torch

from football_env.params import EnvParams
from league import FixedConfig, SelfPlayConfig, handcrafted_id
from league.core import METRIC_GAMES_TOTAL, metric_games
from mappo import metrics as M
from mappo.checkpoint import checkpoint_name, list_checkpoints
from mappo.config import NetworkConfig, PPOConfig
from mappo.runner import Deadline, LocalRunner, RunConfig

NET = NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16)
BOT = handcrafted_id("random")


def make_runner(out_dir: Path | None, device: str = "cpu", **run_overrides) -> LocalRunner:
    """1v1 against `random`, 2 games of 50 steps per iteration, evaluation every 2nd."""
    run = {
        "games_per_worker": 2,
        "fragment_length": 50,
        "chunk_length": 25,
        "eval_every": 2,
        "eval_games": 2,
        "eval_opponents": ("random",),
        "checkpoint_every": 1,
        "keep_checkpoints": 2,
        **run_overrides,
    }
    return LocalRunner(
        env_params=EnvParams.for_team_size(1).replace(episode_length=50),
        network=NET,
        ppo=PPOConfig(epochs=2),
        opponent=FixedConfig(team="random"),
        run=RunConfig(**run),
        out_dir=out_dir,
        seed=0,
        device=device,
    )


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[LocalRunner, list[dict[str, float]], Path]:
    out = tmp_path_factory.mktemp("run")
    runner = make_runner(out)
    history = runner.run(iterations=2)
    return runner, history, out


def test_two_iterations_write_checkpoints(trained) -> None:
    runner, history, out = trained
    assert len(history) == 2
    assert runner.learner.version == 2
    assert runner.checkpoint_dir == out / "checkpoints"
    assert list_checkpoints(out / "checkpoints") == [
        out / "checkpoints" / checkpoint_name(1),
        out / "checkpoints" / checkpoint_name(2),
    ]
    for iteration, metrics in enumerate(history, start=1):
        assert metrics[M.ITERATION] == float(iteration)
        assert metrics[M.AGENT_STEPS] == 100.0 * iteration  # 2 games x 1 player x 50 steps
        assert 0.0 <= metrics[M.LEARNER_BUSY] <= 1.0
        assert metrics[M.AGENT_STEPS_PER_S] > 0.0


def test_evaluation_runs_on_its_schedule(trained) -> None:
    _, history, _ = trained
    score = M.eval_metric("random", "score")
    assert score not in history[0]  # iteration 1: 1 % 2 != 0
    assert 0.0 <= history[1][score] <= 1.0
    for stat in ("win", "draw", "loss"):
        assert M.eval_metric("random", stat) in history[1]
    fractions = sum(history[1][M.eval_metric("random", s)] for s in ("win", "draw", "loss"))
    assert fractions == pytest.approx(1.0)


def test_league_records_the_games_of_every_iteration(trained) -> None:
    runner, history, _ = trained
    # every 50-step fragment ends both games: 2 games per iteration against the bot
    assert runner.league.games_played() == {BOT: 4}
    assert history[1][METRIC_GAMES_TOTAL] == 4.0
    assert history[1][metric_games(BOT)] == 4.0
    assert history[1][M.EPISODES] == 4.0


def test_resume_continues_with_the_same_state(trained, tmp_path: Path) -> None:
    runner, _, out = trained
    shutil.copytree(out / "checkpoints", tmp_path / "checkpoints")
    fresh = make_runner(tmp_path)
    assert fresh.learner.version == 0
    fresh.resume(tmp_path / "checkpoints")  # the newest file in the directory
    assert fresh.learner.version == runner.learner.version == 2
    assert fresh.learner.agent_steps == runner.learner.agent_steps
    assert fresh.learner.episodes == runner.learner.episodes
    assert fresh.league.state_dict() == runner.league.state_dict()
    assert fresh.league.games_played() == runner.league.games_played()
    assert torch.equal(fresh.learner.generator.get_state(), runner.learner.generator.get_state())
    for key, value in runner.learner.policy.state_dict().items():
        assert torch.equal(fresh.learner.policy.state_dict()[key], value), key
    # `run` counts to a total: one more iteration to reach 3
    history = fresh.run(iterations=3)
    assert len(history) == 1
    assert history[0][M.ITERATION] == 3.0
    assert fresh.league.games_played() == {BOT: 6}
    assert [p.name for p in list_checkpoints(tmp_path / "checkpoints")] == [
        checkpoint_name(2),
        checkpoint_name(3),
    ]


def test_resume_from_a_file(trained, tmp_path: Path) -> None:
    _, _, out = trained
    fresh = make_runner(tmp_path)
    fresh.resume(out / "checkpoints" / checkpoint_name(1))
    assert fresh.learner.version == 1
    assert fresh.league.games_played() == {BOT: 2}


def test_log_fn_gets_every_iteration_and_no_out_dir_writes_nothing(tmp_path: Path) -> None:
    logged: list[tuple[dict[str, float], int]] = []
    runner = LocalRunner(
        env_params=EnvParams.for_team_size(1).replace(episode_length=25),
        network=NET,
        ppo=PPOConfig(epochs=1),
        opponent=SelfPlayConfig(),
        run=RunConfig(
            games_per_worker=2,
            fragment_length=25,
            chunk_length=25,
            both_sides=True,
            eval_every=0,
            checkpoint_every=1,
        ),
        out_dir=None,
        device="cpu",
        log_fn=lambda metrics, step: logged.append((metrics, step)),
    )
    assert runner.save() is None
    history = runner.run(iterations=2)
    assert [step for _, step in logged] == [1, 2]
    assert [m for m, _ in logged] == history
    # both sides learn: 2 trajectories of 2 games x 25 steps per iteration
    assert history[1][M.AGENT_STEPS] == 200.0
    assert not any(key.startswith("eval/") for m in history for key in m)
    assert list(tmp_path.iterdir()) == []


def test_run_config_validation() -> None:
    with pytest.raises(ValueError, match="multiple of"):
        RunConfig(fragment_length=50, chunk_length=20)
    with pytest.raises(ValueError, match="games_per_worker"):
        RunConfig(games_per_worker=0)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_evaluation_leaves_a_cuda_learner_on_its_device(tmp_path: Path) -> None:
    runner = make_runner(tmp_path, device="cuda", eval_every=1)
    runner.run(iterations=2)
    assert next(runner.learner.policy.parameters()).device.type == "cuda"


def test_a_resumed_run_is_the_run_that_never_stopped(tmp_path: Path) -> None:
    """Two iterations, a checkpoint, a new runner resumed from it and one more iteration:
    the same weights, counters and league as three iterations straight. Fragments of 25
    steps in 50-step episodes, so the checkpoint falls in the middle of the games."""
    straight = make_runner(None, fragment_length=25, eval_every=0)
    straight.run(iterations=3)
    first = make_runner(tmp_path, fragment_length=25, eval_every=0)
    first.run(iterations=2)
    resumed = make_runner(None, fragment_length=25, eval_every=0)
    resumed.resume(tmp_path / "checkpoints")
    resumed.run(iterations=3)
    for key, value in straight.learner.policy.state_dict().items():
        assert torch.equal(resumed.learner.policy.state_dict()[key], value), key
    for key, value in straight.learner.critic.state_dict().items():
        assert torch.equal(resumed.learner.critic.state_dict()[key], value), key
    assert resumed.learner.agent_steps == straight.learner.agent_steps
    assert resumed.league.state_dict() == straight.league.state_dict()


def test_a_deadline_expires_after_its_minutes() -> None:
    now = [100.0]
    deadline = Deadline(1.5, clock=lambda: now[0])
    now[0] += 89.9
    assert not deadline.expired()
    now[0] += 0.1  # 90 s = 1.5 minutes
    assert deadline.expired()
    assert not Deadline(None, clock=lambda: now[0] * 1e9).expired()


def test_the_budget_stops_a_run_between_iterations() -> None:
    runner = make_runner(None, max_minutes=1e-6, eval_every=0)
    history = runner.run(iterations=50)  # the budget is spent within the first iteration
    assert len(history) == 1
    assert runner.learner.version == 1


@pytest.mark.parametrize("minutes", [0.0, -1.0])
def test_a_budget_must_be_positive(minutes: float) -> None:
    with pytest.raises(ValueError, match="max_minutes"):
        RunConfig(max_minutes=minutes)
