"""A run stopped by SIGINT or SIGTERM loses nothing and says so in one line; `resume=` goes on
in the run's own folder (checkpoints, metrics, wandb run), with both runners."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from orphans import running
from subprocesses import HANG_S, run_guarded
from tiny_train import TINY, run_train

from mappo.logs.history import read_history
from mappo.loop.checkpoint import checkpoint_name, list_checkpoints, load_checkpoint

RAY = (  # the Ray runner on the embedded cluster: 2 worker actors
    "system=ray_local",
    "rollout.num_workers=2",
    "rollout.games_per_worker=2",
)


def start_train(cwd: Path, *overrides: str) -> subprocess.Popen[str]:
    """`python -m mappo.train` in its own process group, as a shell runs it."""
    cwd.mkdir(parents=True, exist_ok=True)
    return subprocess.Popen(
        [sys.executable, "-m", "mappo.train", *TINY, *overrides],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, "WANDB_MODE": "offline", "WANDB_SILENT": "true"},
    )


def wait_for_rows(out: Path, rows: int, process: subprocess.Popen[str], timeout_s=HANG_S) -> None:
    deadline = time.monotonic() + timeout_s
    metrics = out / "metrics.jsonl"
    while time.monotonic() < deadline:
        if metrics.is_file() and len(metrics.read_text().splitlines()) >= rows:
            return
        assert process.poll() is None, process.communicate()[1][-3000:]
        time.sleep(0.2)
    pytest.fail(f"no {rows} rows in {metrics} after {timeout_s} s")


def descendants(pid: int) -> list[int]:
    """The pids of `pid`'s process tree (its session: the trainer started a new one)."""
    ps = subprocess.run(["ps", "-eo", "pid=,sid="], capture_output=True, text=True).stdout
    return [int(p) for p, sid in (line.split() for line in ps.splitlines()) if int(sid) == pid]


@pytest.mark.parametrize(
    ("runner", "signum"),
    [("local", signal.SIGTERM), ("ray", signal.SIGINT)],  # a scheduler; Ctrl-C
)
def test_a_stopped_run_saves_its_last_update_and_resumes_in_its_folder(
    tmp_path: Path, runner: str, signum: signal.Signals
) -> None:
    out = tmp_path / "run"
    system = RAY if runner == "ray" else ()
    process = start_train(
        tmp_path / "cwd",
        "iterations=1000",
        "run.checkpoint_every=100",
        f"hydra.run.dir={out}",
        *system,
    )
    wait_for_rows(out, 2, process)
    group = descendants(process.pid)
    os.killpg(process.pid, signum)  # as Ctrl-C (or a scheduler) signals the whole group
    _, stderr = process.communicate(timeout=HANG_S)
    assert process.returncode == 128 + signum
    assert "Traceback" not in stderr
    (line,) = [ln for ln in stderr.splitlines() if ln.startswith("stopped by")]
    assert line.startswith(f"stopped by {signum.name} after its update in progress: ")
    # the command to go on repeats the run's own overrides (not Hydra's), then resume=
    assert "continue with: python -m mappo.train " in line
    assert " iterations=1000 run.checkpoint_every=100" in line
    assert "hydra.run.dir" not in line
    assert line.endswith(f" resume={out}")
    rows = read_history(out)
    last = rows[-1]["iteration"]
    assert [row["iteration"] for row in rows] == list(range(1, last + 1))
    # the checkpoint is of the last update logged, though none was due (every 100)
    assert [p.name for p in list_checkpoints(out / "checkpoints")] == [checkpoint_name(last)]
    assert f"checkpoints/{checkpoint_name(last)}" in line
    time.sleep(1.0)
    assert [pid for pid in group if running(pid)] == []  # nothing left running
    assert not (out / "eval.md").exists()  # a stopped run is not evaluated

    # resumed (in one process: either runner's checkpoint resumes in both): the same folder,
    # the rows go on, one wandb run id in two parts
    done = run_train(tmp_path / "cwd", f"resume={out}", f"iterations={last + 2}")
    assert f"Outputs in {out}/" in done.stdout
    rows = read_history(out)
    assert [row["iteration"] for row in rows] == list(range(1, last + 3))
    assert rows[-1]["eval/iteration"] == last + 2
    assert load_checkpoint(out / "checkpoints")["iteration"] == last + 2
    parts = sorted((out / "wandb").glob("offline-run-*"))
    assert len(parts) == 2
    assert len({p.name.rsplit("-", 1)[-1] for p in parts}) == 1  # one run id
    assert f"wandb sync --id {parts[0].name.rsplit('-', 1)[-1]} " in done.stdout
    first_config = (out / ".hydra" / "config.yaml").read_text()
    assert "resume: null" in first_config  # the first part's config stays
    (resumed,) = (out / ".hydra").glob("resumed_*/config.yaml")
    assert f"resume: {out}" in resumed.read_text()


@pytest.fixture(scope="module")
def two_updates(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished run folder of two updates, a checkpoint after each (tests copy it)."""
    out = tmp_path_factory.mktemp("two") / "run"
    run_train(out.parent / "cwd", "iterations=2", "run.checkpoint_every=1", f"hydra.run.dir={out}")
    return out


def copied(run: Path, to: Path) -> Path:
    shutil.copytree(run, to)
    return to


def test_rows_of_updates_after_the_checkpoint_are_dropped_on_resume(
    two_updates: Path, tmp_path: Path
) -> None:
    """A run killed (SIGKILL: no time to save) after update 2 with its checkpoint at 1:
    resumed, it makes update 2 again, and its metrics hold each update once."""
    out = copied(two_updates, tmp_path / "run")
    (out / "checkpoints" / checkpoint_name(2)).unlink()  # as if killed before saving it
    run_train(tmp_path / "cwd", f"resume={out}", "iterations=3", "logger=disabled")
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [row["iteration"] for row in rows] == [1, 2, 3]
    assert "(1 rows of later updates dropped from metrics.jsonl)" in (out / "train.log").read_text()


def test_resume_auto_goes_on_in_a_sweeps_job_folders(tmp_path: Path) -> None:
    """The same sweep run twice into one folder (a sweep in parts): the first time its job
    begins (nothing to resume), the second time it resumes its own checkpoint."""
    sweep = tmp_path / "sweep"
    common = (f"hydra.sweep.dir={sweep}", "resume=auto", "logger=disabled", "seed=0")
    run_train(tmp_path / "cwd", "iterations=1", *common, flags=("-m",))
    assert "resumed from" not in (sweep / "0" / "train.log").read_text()
    run_train(tmp_path / "cwd", "iterations=2", *common, flags=("-m",))
    assert [row["iteration"] for row in read_history(sweep / "0")] == [1, 2]  # went on
    assert "resumed from" in (sweep / "0" / "train.log").read_text()


def test_a_damaged_checkpoint_is_found_before_anything_starts(
    two_updates: Path, tmp_path: Path
) -> None:
    out = copied(two_updates, tmp_path / "run")
    newest = out / "checkpoints" / checkpoint_name(2)
    newest.write_bytes(newest.read_bytes()[:100])  # cut short, as by a full disk
    done = run_train(tmp_path, *RAY, f"resume={newest}", check=False)
    assert done.returncode == 1
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith(f"checkpoint error: {newest} is not a readable checkpoint")
    assert "Ray" not in done.stdout + done.stderr  # found before the cluster started
    # the folder falls back to its newest intact checkpoint, with one warning
    run_train(tmp_path / "cwd", f"resume={out}", "iterations=3", "logger=disabled")
    log = (out / "train.log").read_text()
    assert f"the newest checkpoint that loads is {checkpoint_name(1)}" in log
    assert [row["iteration"] for row in read_history(out)] == [1, 2, 3]


def test_a_config_error_leaves_no_run_folder(tmp_path: Path) -> None:
    out = tmp_path / "run"
    done = run_train(tmp_path, "ppo.lr=-1", f"hydra.run.dir={out}", check=False)
    assert done.returncode == 1
    assert done.stderr.strip().startswith("config error: ppo.lr")
    assert not out.exists()


def test_resuming_with_another_network_stops_with_the_command_that_goes_on(
    two_updates: Path, tmp_path: Path
) -> None:
    """`resume=` with a command whose network differs from the run's: one line, before
    anything starts, naming the difference and the run's own overrides; the folder as it was."""
    out = copied(two_updates, tmp_path / "run")
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    done = run_train(
        tmp_path / "cwd", f"resume={out}", "network=feedforward", "iterations=3", check=False
    )
    assert done.returncode == 1
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith(f"config error: resume={out}: a resumed run keeps its env, network")
    assert "network.encoder: 'attention' -> 'feedforward'" in line
    go_on = line.split("; continue with: ", 1)[1].split()
    assert go_on[:3] == ["python", "-m", "mappo.train"]
    # the run's own overrides (its network), with this command's others (iterations=3)
    assert sorted(go_on[3:]) == sorted(
        [*TINY, "run.checkpoint_every=1", "iterations=3", f"resume={out}"]
    )
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before  # nothing added
    # the command it names goes on
    run_guarded([sys.executable, *go_on[1:], "logger=disabled"], cwd=tmp_path, check=True)
    assert [row["iteration"] for row in read_history(out)] == [1, 2, 3]
