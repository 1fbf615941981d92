"""A run's metrics, one JSON line per logged iteration, beside its checkpoints.

    log = MetricsLog(out_dir / METRICS_FILE)
    log.append({"losses/policy": -0.01, ...}, iteration=12)
    rows = read_history(out_dir)     # metrics.jsonl, else the run's offline wandb log

The trainer always writes `metrics.jsonl`, whatever `logger.mode` is, so curves can be drawn
from runs that never talked to wandb (`python -m mappo.evaluation.curves`). Each row holds
the metrics logged at one iteration plus `ITERATION_KEY` and `SECONDS_KEY` (the run's
wall-clock seconds: the trainer passes the run's clock, which resumes continue).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, SupportsFloat

from mappo.logs.wandb_reader import WandbFileError, read_run

METRICS_FILE = "metrics.jsonl"
ITERATION_KEY = "iteration"
SECONDS_KEY = "seconds"
WANDB_STEP = "_step"  # the iteration of a wandb history row
WANDB_RUNTIME = "_runtime"


class HistoryError(ValueError):
    """A run folder with no readable metrics."""


class MetricsLog:
    """Appends one JSON object per call to a `.jsonl` file (created with its folder).

    `SECONDS_KEY` is `clock()` when given (the run's clock, `mappo.loop.schedule.RunClock`, which
    a resumed run sets from its checkpoint); otherwise seconds since this log was opened,
    after the last row's of a file that exists.
    """

    def __init__(self, path: str | Path, *, clock: Callable[[], float] | None = None) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.is_file():
            _drop_torn_tail(self.path)
        if clock is None:
            previous = _read_jsonl(self.path) if self.path.is_file() else []
            offset = float(previous[-1].get(SECONDS_KEY, 0.0)) if previous else 0.0
            begin = time.monotonic()

            def clock() -> float:
                return offset + time.monotonic() - begin

        self._clock = clock

    def keep_until(self, iteration: int) -> int:
        """Drop the rows of updates after `iteration` (those a resumed run, back at its
        checkpoint's update, makes again); returns how many were dropped."""
        if not self.path.is_file():
            return 0
        rows = _read_jsonl(self.path)
        kept = [row for row in rows if int(row.get(ITERATION_KEY, 0)) <= iteration]
        if len(kept) < len(rows):
            tmp = self.path.with_suffix(".tmp")
            tmp.write_text("".join(json.dumps(row, allow_nan=True) + "\n" for row in kept))
            os.replace(tmp, self.path)
        return len(rows) - len(kept)

    def append(self, metrics: Mapping[str, float], *, iteration: int) -> None:
        row = {
            ITERATION_KEY: iteration,
            SECONDS_KEY: round(self._clock(), 3),
            **{k: _plain(v) for k, v in metrics.items()},
        }
        with self.path.open("a") as f:
            f.write(json.dumps(row, allow_nan=True) + "\n")


def read_history(run: str | Path) -> list[dict[str, Any]]:
    """The rows of a run: its `metrics.jsonl` (a file, or the one in a run folder), or the
    history of the offline wandb run under the folder (`_step` as the iteration)."""
    run = Path(run)
    path = run if run.is_file() else run / METRICS_FILE
    if path.is_file():
        return _read_jsonl(path)
    try:
        rows = read_run(run).history
    except WandbFileError as error:
        raise HistoryError(
            f"{run}: no {METRICS_FILE} and no readable wandb run ({error})"
        ) from None
    return [
        {ITERATION_KEY: row.get(WANDB_STEP), SECONDS_KEY: row.get(WANDB_RUNTIME), **row}
        for row in rows
    ]


def _drop_torn_tail(path: Path) -> None:
    """Cut a last line that a killed run left without its newline, so that rows appended
    now start on a line of their own."""
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def _read_jsonl(path: Path) -> list[dict[str, Any]]:
    lines = path.read_text().splitlines()
    rows = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError as error:
            if number == len(lines):  # a last line cut short by a killed run
                break
            raise HistoryError(f"{path}:{number}: not JSON ({error})") from None
    return rows


def _plain(value: Any) -> Any:
    """Numbers (numpy ones too) as Python floats, anything else as it is."""
    if isinstance(value, bool) or not isinstance(value, int | float | SupportsFloat):
        return value
    return float(value)
