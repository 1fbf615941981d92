"""Training curves: a run's metrics log (metrics.jsonl, or its offline wandb run), runs of a
label lined up by iteration, mean and standard error worked by hand, the figure and CSV."""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

import pytest
import wandb
from PIL import Image

from mappo.evaluation.curves import curve, first_above, main, series
from mappo.logs.history import METRICS_FILE, HistoryError, MetricsLog, read_history

SCORE = "eval/naive/score"


def write_run(folder: Path, rows: list[dict]) -> Path:
    folder.mkdir(parents=True)
    (folder / METRICS_FILE).write_text("".join(json.dumps(r) + "\n" for r in rows))
    return folder


def row(iteration: int, score: float | None = None, **more: float) -> dict:
    out = {"iteration": iteration, "seconds": 60.0 * iteration, "train/agent_steps": 100.0}
    out["train/agent_steps"] = 100.0 * iteration
    if score is not None:
        out[SCORE] = score
    return {**out, **more}


def test_series_keeps_the_last_value_of_an_iteration_and_skips_rows_without_it() -> None:
    rows = [row(1), row(2, 0.2), row(3), row(4, 0.4), row(4, 0.5)]  # a final eval repeats 4
    assert series(rows, metric=SCORE, x="iteration") == {2: (2.0, 0.2), 4: (4.0, 0.5)}
    assert series(rows, metric=SCORE, x="hours") == {2: (120 / 3600, 0.2), 4: (240 / 3600, 0.5)}


def test_an_evaluation_logged_later_is_placed_at_the_update_it_measured() -> None:
    """A Ray run's evaluation of update 2 finished during update 4: its point is at update
    2, at update 2's agent-steps and at the clock of update 2 (`eval/seconds`)."""
    score = "eval/naive/score"
    rows = [
        {"iteration": 1, "seconds": 10.0, "train/agent_steps": 100.0},
        {"iteration": 2, "seconds": 20.0, "train/agent_steps": 200.0},
        {"iteration": 3, "seconds": 30.0, "train/agent_steps": 300.0},
        {
            "iteration": 4,
            "seconds": 40.0,
            "train/agent_steps": 400.0,
            score: 0.7,
            "eval/iteration": 2.0,
            "eval/seconds": 21.0,
        },
        {"iteration": 4, "seconds": 41.0, score: 0.9, "eval/iteration": 4.0, "eval/seconds": 40.5},
    ]
    assert series(rows, metric=score, x="iteration") == {2: (2.0, 0.7), 4: (4.0, 0.9)}
    assert series(rows, metric=score, x="agent_steps") == {2: (200.0, 0.7), 4: (400.0, 0.9)}
    hours = series(rows, metric=score, x="hours")
    assert hours == {2: (21.0 / 3600, 0.7), 4: (40.5 / 3600, 0.9)}
    # training metrics stay at their own rows
    assert series(rows, metric="train/agent_steps", x="iteration")[4] == (4.0, 400.0)


def test_first_above_is_the_first_point_past_the_level() -> None:
    rows = [
        {"iteration": i, "seconds": 60.0 * i, "eval/naive/score": v}
        for i, v in ((1, 0.2), (2, 0.5), (3, 0.6), (4, 0.4), (5, 0.7))
    ]
    c = curve("a", [rows], metric="eval/naive/score", x="hours")
    assert first_above(c, 0.5) == pytest.approx(3 / 60)  # 0.5 itself is not above
    assert first_above(c, 0.9) is None


def test_metrics_log_keeps_rows_up_to_an_update(tmp_path: Path) -> None:
    log = MetricsLog(tmp_path / METRICS_FILE, clock=lambda: 1.0)
    for iteration in (1, 2, 3, 3, 4):
        log.append({"x": float(iteration)}, iteration=iteration)
    assert log.keep_until(2) == 3
    assert [row["iteration"] for row in read_history(tmp_path)] == [1, 2]
    assert log.keep_until(5) == 0
    log.append({"x": 3.0}, iteration=3)
    assert [row["iteration"] for row in read_history(tmp_path)] == [1, 2, 3]


def test_curve_means_over_runs_at_the_iterations_all_of_them_logged() -> None:
    # run a: 0.2 @ 10, 0.6 @ 20, 0.9 @ 30; run b: 0.4 @ 10, 0.8 @ 20 (it stopped early)
    a = [row(10, 0.2), row(20, 0.6), row(30, 0.9)]
    b = [row(10, 0.4), row(20, 0.8)]
    c = curve("full", [a, b], metric=SCORE, x="agent_steps")
    assert c.iterations.tolist() == [10, 20]
    assert c.x.tolist() == [1000.0, 2000.0]
    assert c.mean.tolist() == pytest.approx([0.3, 0.7])
    # two runs 0.2 apart: sample std 0.1414, / sqrt(2) = 0.1
    assert c.stderr.tolist() == pytest.approx([0.1, 0.1])
    single = curve("one", [a], metric=SCORE, x="iteration")
    assert single.mean.tolist() == [0.2, 0.6, 0.9]
    assert all(math.isnan(e) for e in single.stderr)


def test_the_command_writes_the_figure_and_the_table(tmp_path: Path, capsys) -> None:
    a = write_run(tmp_path / "a", [row(1), row(2, 0.25), row(4, 0.75)])
    b = write_run(tmp_path / "b", [row(2, 0.75), row(4, 0.25)])
    c = write_run(tmp_path / "c", [row(2, 0.5)])
    out = tmp_path / "fig" / "fig6.png"
    assert main([f"full={a},{b}", str(c), "--metric", SCORE, "--out", str(out)]) == 0
    assert Image.open(out).size == (420, 340)
    rows = list(csv.DictReader(out.with_suffix(".csv").open()))
    assert [(r["label"], r["iteration"], float(r["mean"]), r["runs"]) for r in rows] == [
        ("full", "2", 0.5, "2"),
        ("full", "4", 0.5, "2"),
        ("c", "2", 0.5, "1"),  # a bare run is labelled by its folder
    ]
    assert "full  eval/naive/score         2 run(s), 2 points" in capsys.readouterr().out


def test_runs_that_cannot_be_read_or_have_no_such_metric_fail_clearly(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path / "missing")])
    assert exit_info.value.code == 2
    run = write_run(tmp_path / "run", [row(1)])
    with pytest.raises(SystemExit):
        main([str(run), "--metric", "eval/nobody/score", "--out", str(tmp_path / "x.png")])
    assert not (tmp_path / "x.png").exists()
    (run / METRICS_FILE).write_text('{"iteration": 1}\nnot json\n{"iteration": 3}\n')
    with pytest.raises(HistoryError, match=r"metrics.jsonl:2: not JSON"):
        read_history(run)


def test_metrics_log_appends_and_a_torn_last_line_is_dropped(tmp_path: Path) -> None:
    log = MetricsLog(tmp_path / "out" / METRICS_FILE)
    log.append({SCORE: 0.5}, iteration=1)
    log.append({SCORE: 0.75}, iteration=2)
    with (tmp_path / "out" / METRICS_FILE).open("a") as f:
        f.write('{"iteration": 3, "eval/na')  # the run was killed mid-write
    rows = read_history(tmp_path / "out")
    assert [(r["iteration"], r[SCORE]) for r in rows] == [(1, 0.5), (2, 0.75)]
    assert rows[0]["seconds"] <= rows[1]["seconds"]
    resumed = MetricsLog(tmp_path / "out" / METRICS_FILE)  # without a clock: after the last row
    resumed.append({SCORE: 1.0}, iteration=3)  # the torn line is gone, the new row is whole
    again = read_history(tmp_path / "out")
    assert [(r["iteration"], r[SCORE]) for r in again] == [(1, 0.5), (2, 0.75), (3, 1.0)]
    assert again[-1]["seconds"] >= rows[1]["seconds"]
    clocked = MetricsLog(tmp_path / "out" / METRICS_FILE, clock=lambda: 600.0)  # the run's
    clocked.append({SCORE: 1.0}, iteration=4)
    assert read_history(tmp_path / "out")[-1]["seconds"] == 600.0


def test_without_metrics_jsonl_the_offline_wandb_run_is_read(tmp_path: Path) -> None:
    os.environ["WANDB_SILENT"] = "true"
    run = wandb.init(mode="offline", dir=str(tmp_path), settings=wandb.Settings(console="off"))
    for iteration, score in ((1, 0.25), (2, 0.5)):
        run.log({SCORE: score}, step=iteration)
    run.finish()
    rows = read_history(tmp_path)
    assert [(r["iteration"], r[SCORE]) for r in rows] == [(1, 0.25), (2, 0.5)]
