"""The training entry point end to end: `python -m mappo.train` on tiny settings writes its
checkpoint, evaluation tables, video and offline wandb run into Hydra's output folder (the job
folders of a sweep), nothing into the working directory, and `resume=` continues a run."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from tiny_train import EPISODE, OPPONENTS, TINY, run_train

from football_env.params import EnvParams
from football_env.replay.recording import MatchRecording
from mappo.config import schema
from mappo.config.learning import NetworkConfig
from mappo.config.schema import TrainSettings
from mappo.evaluation.games import EvalResult, evaluate
from mappo.evaluation.video import record_policy_game, record_policy_match
from mappo.logs.history import read_history
from mappo.logs.wandb_reader import read_run
from mappo.loop.checkpoint import CONFIG_KEY, CheckpointError, load_checkpoint
from mappo.loop.local import LocalRunner
from mappo.networks.policy import Policy
from mappo.resume import checkpoint_source
from mappo.train import (
    CONFIG_DIR,
    EVAL_COLUMNS,
    build_runner,
    format_eval_table,
    train,
    write_eval_tables,
)


def frames(video: Path) -> int:
    return imageio_ffmpeg.count_frames_and_secs(str(video))[0]


def check_outputs(out: Path, *, iteration: int, seed: int) -> None:
    """A finished run's folder: checkpoint, tables, video, log, config, one wandb run."""
    checkpoint = load_checkpoint(out / "checkpoints")
    assert checkpoint["iteration"] == iteration
    assert checkpoint[CONFIG_KEY]["seed"] == seed  # the resolved config travels with the state
    assert checkpoint[CONFIG_KEY]["out_dir"] == str(out)
    rows = list(csv.DictReader((out / "eval.csv").open()))
    assert [row["opponent"] for row in rows] == OPPONENTS
    assert list(rows[0]) == list(EVAL_COLUMNS)
    for row in rows:
        wins, draws, losses = (int(row[k]) for k in ("wins", "draws", "losses"))
        assert wins + draws + losses == int(row["games"]) == 4
        assert float(row["score"]) == pytest.approx((wins + 0.5 * draws) / 4)
    table = (out / "eval.md").read_text()
    assert all(f"| {name} | 4 |" in table for name in OPPONENTS)
    assert frames(out / "match.mp4") == EPISODE + 1  # the kick-off and one per step
    match = MatchRecording.load(out / "match.npz")  # the game of the video, recorded
    assert match.pos.shape[0] == EPISODE + 1
    assert match.team_names[1] == "naive"
    assert "<canvas" in (out / "match.html").read_text()
    rows = read_history(out)  # metrics.jsonl, one row per iteration
    logged = [row["iteration"] for row in rows]  # a resumed run logs from where it went on
    assert logged == [*range(logged[0], iteration + 1)]
    assert "losses/policy" in rows[0]
    assert "eval/random/score" in rows[-1]  # the final evaluation, of the last update
    assert rows[-1]["eval/iteration"] == iteration
    assert (out / ".hydra" / "config.yaml").is_file()
    assert f"iteration {iteration}:" in (out / "train.log").read_text()
    run = read_run(out)
    assert run.config["seed"] == seed
    assert run.config["out_dir"] == str(out)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, str]:
    """(working directory, output folder, stdout) of a two-iteration run."""
    root = tmp_path_factory.mktemp("tiny")
    cwd, out = root / "cwd", root / "run"
    done = run_train(
        cwd, "iterations=2", "run.eval_every=1", "logger.video_every=1", f"hydra.run.dir={out}"
    )
    return cwd, out, done.stdout


def test_a_run_writes_everything_into_its_output_folder(tiny_run):
    cwd, out, _ = tiny_run
    check_outputs(out, iteration=2, seed=0)
    assert list(cwd.iterdir()) == []  # nothing in the working directory
    wandb_dir = out / "wandb"
    assert [p.name.startswith("offline-run-") for p in wandb_dir.glob("*run-*")] == [True]


def test_the_wandb_run_holds_losses_evaluations_tables_and_the_video(tiny_run):
    _, out, _ = tiny_run
    run = read_run(out)
    assert [row["_step"] for row in run.history] == [1, 2]
    for row in run.history:
        assert {"losses/policy", "losses/value", "train/agent_steps_per_s"} <= set(row)
        assert {f"eval/{name}/score" for name in OPPONENTS} <= set(row)  # run.eval_every=1
    # a match video every `logger.video_every` iterations, besides the final match.mp4
    assert [row["media/match"]["_type"] for row in run.history] == ["video-file"] * 2
    assert sorted(p.name for p in (out / "videos").iterdir()) == [
        "match_00000001.mp4",
        "match_00000002.mp4",
    ]
    last = run.history[-1]
    assert last["eval/table"]["_type"] == "table-file"
    assert last["eval/table"]["nrows"] == len(OPPONENTS)
    assert last["media/match"]["_type"] == "video-file"
    assert run.config["name"] == "smoke"
    assert run.config["iterations"] == 2
    assert run.config["opponent"] == {"name": "fixed", "team": "random", "window": 1000}


def test_the_end_of_a_run_prints_the_table_and_where_the_files_are(tiny_run):
    _, out, stdout = tiny_run
    assert "| opponent | games | W / D / L | score ± s.e. |" in stdout
    assert f"Outputs in {out}/" in stdout
    for line in (
        "checkpoints/checkpoint_00000002.pt",
        "eval.md, eval.csv",
        "match.mp4",
        "match.html",
        "metrics.jsonl",
    ):
        assert line in stdout
    assert "wandb sync " in stdout


def test_resume_into_a_folder_it_names_continues_the_run_there(tiny_run, tmp_path):
    """A new folder only when asked for (`hydra.run.dir`); the first run's stays as it was
    (resuming in the run's own folder: test_stop_and_resume.py)."""
    _, first, _ = tiny_run
    rows_before = (first / "metrics.jsonl").read_text()
    out = tmp_path / "resumed"
    run_train(tmp_path / "cwd", "iterations=3", f"resume={first}", f"hydra.run.dir={out}")
    check_outputs(out, iteration=3, seed=0)
    assert "resumed from" in (out / "train.log").read_text()
    assert [row["_step"] for row in read_run(out).history] == [3]  # only the new update
    assert (first / "metrics.jsonl").read_text() == rows_before
    assert not list((first / ".hydra").glob("resumed_*"))
    assert list((tmp_path / "cwd").iterdir()) == []


def test_a_sweep_gives_every_job_its_own_folder(tmp_path):
    sweep = tmp_path / "sweep"
    cwd = tmp_path / "cwd"
    run_train(cwd, "seed=0,1", "iterations=1", f"hydra.sweep.dir={sweep}", flags=("-m",))
    assert sorted(p.name for p in sweep.iterdir()) == ["0", "1", "multirun.yaml"]
    for seed in (0, 1):
        check_outputs(sweep / str(seed), iteration=1, seed=seed)
    assert list((tmp_path / "cwd").iterdir()) == []


# -- the pieces, in process -------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny_settings(tmp_path_factory: pytest.TempPathFactory) -> TrainSettings:
    out = tmp_path_factory.mktemp("settings")
    schema.register()
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[*TINY, "logger=disabled", f"out_dir={out}"])
    return schema.build(cfg)


def test_build_runner_wires_the_local_runner(tiny_settings):
    with build_runner(tiny_settings) as runner:
        assert isinstance(runner, LocalRunner)
        assert runner.checkpoints.checkpoint_dir == tiny_settings.out_dir / "checkpoints"
        assert runner.spec.env.episode_length == EPISODE
        assert runner.learner.network == tiny_settings.spec.network


def test_a_file_that_is_no_checkpoint_stops_resume(tiny_settings, tmp_path):
    junk = tmp_path / "checkpoint_00000001.pt"
    junk.write_bytes(b"not a checkpoint")
    bad = TrainSettings(**{**vars(tiny_settings), "resume": junk, "out_dir": tmp_path})
    with pytest.raises(CheckpointError, match="is not a readable checkpoint"):
        train(bad, config={})


def test_checkpoint_source_finds_a_runs_checkpoints_folder(tmp_path):
    (tmp_path / "checkpoints").mkdir()
    assert checkpoint_source(tmp_path) == tmp_path / "checkpoints"
    assert checkpoint_source(tmp_path / "checkpoints") == tmp_path / "checkpoints"
    file = tmp_path / "checkpoints" / "checkpoint_00000004.pt"
    assert checkpoint_source(file) == file


RESULTS = {
    # 2 wins, 1 draw, 1 loss: score (2 + 0.5) / 4 = 0.625
    "naive": EvalResult(
        games=4,
        wins=2,
        draws=1,
        losses=1,
        score=0.625,
        score_stderr=0.125,
        goals_for=1.5,
        goals_against=0.75,
    ),
    "random": EvalResult(
        games=4,
        wins=4,
        draws=0,
        losses=0,
        score=1.0,
        score_stderr=0.0,
        goals_for=3.0,
        goals_against=0.0,
    ),
}


def test_the_evaluation_table_in_markdown_and_csv(tmp_path):
    assert format_eval_table(RESULTS).splitlines() == [
        "| opponent | games | W / D / L | score ± s.e. | goals for | goals against |",
        "|---|---:|---:|---:|---:|---:|",
        "| naive | 4 | 2 / 1 / 1 | 0.625 ± 0.125 | 1.50 | 0.75 |",
        "| random | 4 | 4 / 0 / 0 | 1.000 ± 0.000 | 3.00 | 0.00 |",
    ]
    write_eval_tables(RESULTS, tmp_path)
    assert (tmp_path / "eval.md").read_text().startswith(format_eval_table(RESULTS))
    rows = list(csv.reader((tmp_path / "eval.csv").open()))
    assert rows == [
        list(EVAL_COLUMNS),
        ["naive", "4", "2", "1", "1", "0.625", "0.125", "1.5", "0.75", "0"],
        ["random", "4", "4", "0", "0", "1.0", "0.0", "3.0", "0.0", "0"],
    ]


def test_the_evaluation_table_names_void_games(tmp_path):
    voided = {**RESULTS, "naive": dataclasses.replace(RESULTS["naive"], voided=2)}
    lines = format_eval_table(voided).splitlines()
    assert lines[-1] == "Void (cut short by server faults, replayed, not counted): 2 against naive"
    write_eval_tables(voided, tmp_path)
    assert list(csv.reader((tmp_path / "eval.csv").open()))[1][-1] == "2"


def test_a_match_video_has_the_kickoff_and_one_frame_per_step(tmp_path):
    policy = Policy(NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=16))
    params = EnvParams.for_team_size(2, episode_length=12)
    path = record_policy_match(policy, "naive", params=params, path=tmp_path / "m.mp4", seed=3)
    assert path == tmp_path / "m.mp4"
    assert frames(path) == 13
    gif = record_policy_match(policy, policy, params=params, path=tmp_path / "m.gif", seed=3)
    assert gif.stat().st_size > 0


def test_a_recorded_policy_game_is_that_game_of_an_evaluation():
    torch.manual_seed(0)
    policy = Policy(NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=16))
    params = EnvParams.for_team_size(2, episode_length=100)
    result = evaluate(policy, "naive", games=3, params=params, seed=5)
    recordings = [
        record_policy_game(policy, "naive", params=params, seed=5, num_games=3, game=g)
        for g in range(3)
    ]
    assert [r.team_names for r in recordings] == [("policy", "naive")] * 3
    assert [r.num_steps for r in recordings] == [100] * 3
    # The same batch with the players seeded alike: the recorded games are the evaluation's
    # games (here naive wins them 1-0, 1-0 and 2-0: 4 / 3 goals a game).
    final = np.array([r.score[-1] for r in recordings])  # [3, 2]
    assert final[:, 1].sum() > 0
    assert final[:, 0].mean() == pytest.approx(result.goals_for)
    assert final[:, 1].mean() == pytest.approx(result.goals_against)
    assert (result.wins, result.losses) == (
        (final[:, 0] > final[:, 1]).sum(),
        (final[:, 0] < final[:, 1]).sum(),
    )


def test_a_wall_clock_budget_ends_the_run_with_its_checkpoint_and_evaluation(tmp_path):
    out = tmp_path / "run"
    # the run's clock starts with the run (the logger and runner start-up count): 0.15 minutes
    # pass within a few iterations, 1,000 are never reached
    run_train(tmp_path / "cwd", "iterations=1000", "run.max_minutes=0.15", f"hydra.run.dir={out}")
    done = load_checkpoint(out / "checkpoints")["iteration"]
    assert 0 < done < 1000
    check_outputs(out, iteration=done, seed=0)
    assert "wall-clock budget of 0.15 minutes: " in (out / "train.log").read_text()
    # the run's own clock, in metrics.jsonl: most of the 9 s spent, none started past them
    assert read_history(out)[-1]["seconds"] >= 4.5


def test_a_resumed_run_spends_only_the_rest_of_its_budget(tiny_run, tmp_path):
    """The checkpoint keeps the run's clock: resumed with the budget already spent, the run
    makes no more updates; its metrics' seconds go on from the checkpoint's."""
    _, first, _ = tiny_run
    second = tmp_path / "second"
    spent = load_checkpoint(first / "checkpoints")["seconds"]
    assert spent > 0
    budget = f"run.max_minutes={spent / 60 / 2}"  # half of what the first run took
    run_train(
        tmp_path / "cwd", "iterations=5", f"resume={first}", budget, f"hydra.run.dir={second}"
    )
    assert load_checkpoint(second / "checkpoints")["iteration"] == 2  # no update was made
    assert not (second / "metrics.jsonl").exists()  # nothing new to log
    assert "| random | 4 |" in (second / "eval.md").read_text()  # update 2's final evaluation


def test_init_from_starts_a_2v2_run_from_a_1v1_runs_weights(tiny_run, tmp_path):
    _, first, _ = tiny_run
    out = tmp_path / "run"
    run_train(
        tmp_path / "cwd",
        "iterations=1",
        "env.team_sizes=[2,2]",
        f"init_from={first}",
        f"hydra.run.dir={out}",
        "logger=disabled",
    )
    assert f"policy and critic start from {first}" in (out / "train.log").read_text()
    assert load_checkpoint(out / "checkpoints")["iteration"] == 1  # counters start at 0


def test_init_from_weights_of_other_sizes_is_one_line(tiny_run, tmp_path):
    _, first, _ = tiny_run
    done = run_train(
        tmp_path,
        "iterations=1",
        "network.lstm_size=16",
        f"init_from={first}",
        f"hydra.run.dir={tmp_path / 'run'}",
        "logger=disabled",
        check=False,
    )
    assert done.returncode == 1
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("checkpoint error: init_from: the weights of ")
    assert "do not fit this run's network" in line
