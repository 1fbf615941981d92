"""Weights & Biases logging of a training run: config, metrics, tables, videos.

    logger = WandbLogger(WandbConfig(mode="offline"), name="smoke", run_config=config, out_dir=out)
    runner = LocalRunner(spec, hooks=Hooks(row=logger.log))  # every row, step=iteration
    logger.log_table(EVAL_TABLE, columns, rows, iteration)
    logger.log_video(VIDEO, out / "match.mp4", iteration)
    logger.finish()                                    # or use it as a context manager

`mode="offline"` (the default) needs no account and no network: the run is written to
`<out_dir>/wandb/offline-run-*/` and can be uploaded later with `wandb sync <that folder>` or
read back with `mappo.logs.wandb_reader`. A run resumed in its folder keeps its wandb run id and
resumes that run (online at once; offline each part is a folder of that id, and
`wandb sync --id <id> <out_dir>/wandb/offline-run-*` uploads them in order as one run).
`online` streams to wandb.ai (log in first), `disabled`
makes every call a no-op. Nothing prompts and nothing is printed (`silent`).

Metric names are those of `mappo.logs.metrics` and `league.core` (`losses/*`, `train/*`, `env/*`,
`eval/<team>/*`, `league/*`; `eval/*` are plotted against `eval/iteration`, the update
each evaluation measured); every `table_every` iterations the league's per-opponent win
rates, sampling probabilities and game counts are also logged as one table, `league/table`.
"""

from __future__ import annotations

import logging
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal

import wandb

from league.core import metric_games, metric_p, metric_win_rate
from mappo.logs.metrics import EVAL_ITERATION

log = logging.getLogger(__name__)

Mode = Literal["offline", "online", "disabled"]
MODES: tuple[Mode, ...] = ("offline", "online", "disabled")

# Keys of what is logged besides the scalar metrics.
LEAGUE_TABLE: Final = "league/table"  # opponent, win_rate, p, games: one row per opponent
EVAL_TABLE: Final = "eval/table"  # the final evaluation, one row per opponent
VIDEO: Final = "media/match"  # a game of the trained policy against a handcrafted team

LEAGUE_COLUMNS: Final = ("opponent", "win_rate", "p", "games")
_WIN_RATE_PREFIX = metric_win_rate("")
_P_PREFIX = metric_p("")
_GAMES_PREFIX = metric_games("")
# a run's folder under <out_dir>/wandb: [offline-]run-<date>_<time>-<id>[-<part>]
_RUN_FOLDER = re.compile(r"^(?:offline-)?run-\d{8}_\d{6}-([a-z0-9]+)(?:-\d+)?$")


def existing_run_id(out_dir: str | Path) -> str | None:
    """The id of the newest wandb run written under `out_dir` (a run folder being resumed),
    None when there is none."""
    folder = Path(out_dir) / "wandb"
    found = [
        (path.stat().st_mtime, match.group(1))
        for path in (folder.iterdir() if folder.is_dir() else ())
        if path.is_dir() and (match := _RUN_FOLDER.match(path.name))
    ]
    return max(found)[1] if found else None


@dataclass(frozen=True)
class WandbConfig:
    """The `logger` config group: where and how a run is recorded."""

    mode: Mode = "offline"
    project: str = "football-marl"
    entity: str | None = None  # a wandb user or team; None: the logged-in user's default
    group: str | None = None  # groups runs in the wandb UI (e.g. the seeds of one sweep)
    tags: tuple[str, ...] = ()
    table_every: int = 10  # iterations between league tables; 0: never
    video_every: int = 0  # iterations between match videos during training; 0: only at the end

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"WandbConfig.mode must be one of {MODES}, got {self.mode!r}")
        if not self.project:
            raise ValueError("WandbConfig.project must be a non-empty string")
        for key in ("table_every", "video_every"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"WandbConfig.{key} must be an int, got {value!r}")
            if value < 0:
                raise ValueError(f"WandbConfig.{key} must be >= 0, got {value}")
        object.__setattr__(self, "tags", tuple(self.tags))


def league_table_rows(metrics: Mapping[str, float]) -> list[list[Any]]:
    """Rows (opponent, win rate, sampling probability, games) of the league metrics present.

    {"league/win_rate/snapshot_10": 0.4, "league/p/snapshot_10": 0.25,
     "league/games/snapshot_10": 120.0} -> [["snapshot_10", 0.4, 0.25, 120]]
    """
    rows = []
    for key in sorted(k for k in metrics if k.startswith(_WIN_RATE_PREFIX)):
        opponent = key.removeprefix(_WIN_RATE_PREFIX)
        p = metrics.get(_P_PREFIX + opponent)
        games = metrics.get(_GAMES_PREFIX + opponent)
        rows.append([opponent, metrics[key], p, None if games is None else int(games)])
    return rows


class WandbLogger:
    """One wandb run, written under `out_dir` (the Hydra output folder of the job); a folder
    that has one already (a resumed run) goes on with its id (`existing_run_id`)."""

    def __init__(
        self,
        config: WandbConfig,
        *,
        name: str,
        run_config: Mapping[str, Any],
        out_dir: str | Path,
    ) -> None:
        self.config = config
        out_dir = Path(out_dir).resolve()
        out_dir.mkdir(parents=True, exist_ok=True)
        # Staged media and tables belong to the run (an offline run needs them to sync later);
        # wandb reads this folder from the environment only.
        os.environ["WANDB_DATA_DIR"] = str(out_dir / "wandb" / "data")
        run_id = existing_run_id(out_dir) if config.mode != "disabled" else None
        self.run = wandb.init(
            id=run_id,
            resume="allow" if run_id is not None else None,
            mode=config.mode,
            project=config.project,
            entity=config.entity,
            group=config.group,
            tags=list(config.tags),
            name=name,
            dir=str(out_dir),
            config=dict(run_config),
            settings=wandb.Settings(silent=True, console="off", reinit="finish_previous"),
        )
        self.run.define_metric(EVAL_ITERATION)
        self.run.define_metric("eval/*", step_metric=EVAL_ITERATION)
        self.resumed = run_id is not None
        log.info(
            "wandb %s run %sin %s",
            config.mode,
            f"{run_id} resumed " if self.resumed else "",
            self.run_dir or "(disabled)",
        )

    @property
    def run_dir(self) -> Path | None:
        """The run folder (`.../wandb/offline-run-*`), None when disabled."""
        if self.config.mode == "disabled":
            return None
        return Path(self.run.dir).parent

    def log(self, metrics: Mapping[str, float], iteration: int) -> None:
        """Scalars at `step=iteration` (a `Hooks.row`), plus the league table."""
        data: dict[str, Any] = dict(metrics)
        every = self.config.table_every
        rows = league_table_rows(metrics) if every and iteration % every == 0 else []
        if rows:
            data[LEAGUE_TABLE] = wandb.Table(columns=list(LEAGUE_COLUMNS), data=rows)
        self.run.log(data, step=iteration)

    def log_table(
        self, key: str, columns: Sequence[str], rows: Sequence[Sequence[Any]], iteration: int
    ) -> None:
        self.run.log(
            {key: wandb.Table(columns=list(columns), data=[list(r) for r in rows])},
            step=iteration,
        )

    def log_video(
        self, key: str, path: str | Path, iteration: int, *, caption: str | None = None
    ) -> None:
        """A video file (MP4 or GIF; the format follows the extension) as `wandb.Video`."""
        self.run.log({key: wandb.Video(str(path), caption=caption)}, step=iteration)

    def finish(self, exit_code: int = 0) -> None:
        """End the run and wait until it is on disk.

        `run.finish` alone can return before wandb's service has written the run's log file
        (offline runs with tables or videos); `wandb.teardown` flushes it and stops the
        service, which the next `wandb.init` starts again.
        """
        self.run.finish(exit_code=exit_code)
        wandb.teardown(exit_code=exit_code)

    def __enter__(self) -> WandbLogger:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: object
    ) -> None:
        """Finish the run; an exception marks it failed (exit code 1, or the `exit_status`
        it has: a run stopped by a signal)."""
        self.finish(exit_code=0 if exc is None else getattr(exc, "exit_status", 1))
