"""Train MA-PPO on the football simulator: `python -m mappo.train experiment=smoke`.

Hydra composes `conf/config.yaml` with its groups (env, network, opponent, system, logger)
and an optional `experiment=` preset; `mappo.config.schema.build` turns the result into validated
config dataclasses. Then, top to bottom: seed, build the logger and the training system,
train, checkpoint, evaluate against the handcrafted teams, record a match, report.

Everything a run writes lands in its Hydra output folder (`out_dir`, the job folder in a
`-m` sweep):

    .hydra/                      the composed config and the overrides
    train.log                    the job's log
    checkpoints/checkpoint_*.pt  the last `run.keep_checkpoints` checkpoints
    eval.md, eval.csv            the final evaluation, one row per opponent
    match.mp4                    the policy (home) against `naive` (away), one episode
    match.html, match.npz        the same game: a replay viewer page, and its recording
    metrics.jsonl                every iteration's metrics, one JSON line each
    wandb/offline-run-*/         the wandb run (`wandb sync` uploads it)

`build_runner` is the seam between the entry point and the training system: `system.runner`
picks `LocalRunner` (one process) or the Ray actors of `mappo.distributed`.
"""

from __future__ import annotations

import contextlib
import csv
import logging
import os
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import hydra
import torch
from omegaconf import DictConfig, OmegaConf

from football_env.replay.render import render_recording, write_video
from football_env.replay.viewer import write_viewer
from mappo.cli import run_command
from mappo.config import schema
from mappo.config.schema import TrainSettings
from mappo.evaluation.contestants import Contestant
from mappo.evaluation.games import EvalResult
from mappo.evaluation.video import record_policy_game, record_policy_match
from mappo.logs.history import METRICS_FILE, MetricsLog
from mappo.logs.wandb_logger import EVAL_TABLE, VIDEO, WandbLogger
from mappo.loop.checkpoint import checkpoint_file, load_checkpoint
from mappo.loop.interrupts import Interrupted, Interrupts, ProcessesStopped
from mappo.loop.local import LocalRunner
from mappo.loop.schedule import (
    NO_HOOKS,
    Evaluation,
    Hooks,
    RunClock,
    WeightsFn,
)
from mappo.networks.policy import Policy
from mappo.resume import check_resumable, checkpoint_source, initial_weights, stopped

log = logging.getLogger(__name__)

CONFIG_DIR = Path(__file__).resolve().parent.parent / "conf"
VIDEO_OPPONENT = "naive"
EVAL_MD, EVAL_CSV, VIDEO_FILE = "eval.md", "eval.csv", "match.mp4"
RECORDING_FILE, VIEWER_FILE = "match.npz", "match.html"  # the same game as the video
EVAL_COLUMNS = (
    "opponent",
    "games",
    "wins",
    "draws",
    "losses",
    "score",
    "score_stderr",
    "goals_for",
    "goals_against",
    "voided",
)

schema.register()


class LearnerHandle(Protocol):
    @property
    def version(self) -> int: ...

    def weights(self) -> dict[str, torch.Tensor]: ...


class Runner(Protocol):
    """What the entry point needs from a training system (`LocalRunner`, the Ray runner)."""

    @property
    def learner(self) -> LearnerHandle: ...

    eval_opponents: list[Contestant]  # `run.eval_opponents`, loaded
    stopped: bool  # `run` ended on its `stop()`
    final_evaluation: Evaluation | None  # of the last update, once `run` has returned

    def run(
        self, iterations: int, *, stop: Callable[[], bool] | None = None
    ) -> list[dict[str, float]]: ...

    def save(self) -> Path | None: ...

    def resume(self, source: str | Path | Mapping[str, Any]) -> None: ...


@contextlib.contextmanager
def build_runner(
    settings: TrainSettings,
    *,
    hooks: Hooks = NO_HOOKS,
    clock: RunClock | None = None,
    config: Mapping[str, Any] | None = None,
) -> Iterator[Runner]:
    """The training system `settings.system.runner` names, writing under `out_dir` (with
    `config`, the resolved run config, in every checkpoint); closed (Ray actors killed) when
    the `with` block ends. With `init_from` (and no `resume`, which brings its own weights)
    the learner starts from that checkpoint's weights."""
    init = None
    if settings.init_from is not None and settings.resume is None:
        init = initial_weights(settings.init_from, settings.spec)
        log.info("policy and critic start from %s", settings.init_from)
    options: dict[str, Any] = {
        "out_dir": settings.out_dir,
        "config": None if config is None else dict(config),
        "device": settings.system.device,
        "init": init,
        "clock": clock,
        "hooks": hooks,
    }
    if settings.ray is None:
        with LocalRunner(settings.spec, **options) as local:
            yield local
        return
    from mappo.distributed import RayRunner

    with RayRunner(settings.spec, settings.ray, **options) as runner:
        yield runner


@dataclass(frozen=True)
class TrainResult:
    iteration: int  # the learner's last update
    results: dict[str, EvalResult]  # the final evaluation, by opponent
    checkpoint: Path | None
    wandb_run: Path | None  # the wandb run folder; None when the logger is disabled
    video: bool = True  # match.mp4/.html/.npz were written (football_env runs)


def train(settings: TrainSettings, *, config: Mapping[str, Any]) -> TrainResult:
    """One training run; `config` (the resolved config) is recorded with the wandb run.

    A resumed run (`settings.resume`) goes on in its folder when it is given one: its
    checkpoints, its `metrics.jsonl` (rows of updates after the checkpoint, which are made
    again, are dropped) and its wandb run. SIGINT or SIGTERM stops it after the update in
    progress, saved (`Stopped`); a second signal stops it at once."""
    out, spec = settings.out_dir, settings.spec
    # a checkpoint that does not load stops the run here, before any process starts
    resume_from = None if settings.resume is None else checkpoint_source(settings.resume)
    resumed = None if resume_from is None else load_checkpoint(resume_from)
    if resumed is not None:
        check_resumable(settings, resumed, config)
    torch.manual_seed(spec.seed)  # every part also seeds its own generators from it
    if settings.system.torch_threads is not None:
        torch.set_num_threads(settings.system.torch_threads)

    n_home, n_away = spec.env.team_sizes
    log.info(
        "%s: %dv%d against %s, %d iterations, %s runner; writing to %s",
        settings.name,
        n_home,
        n_away,
        spec.opponent.NAME,
        settings.iterations,
        settings.system.runner,
        out,
    )
    logger = WandbLogger(settings.logger, name=settings.name, run_config=config, out_dir=out)
    clock = RunClock()  # the run's wall clock; a resumed run goes on from its checkpoint's
    history = MetricsLog(out / METRICS_FILE, clock=clock.seconds)  # whatever logger.mode is
    # videos and replays are drawn from football_env games; a server run has none
    videos = not spec.simulator.on_server
    if not videos:
        log.info("games run on %s: no match videos (watch with rcssmonitor)", spec.simulator.name)

    def log_row(metrics: Mapping[str, float], iteration: int) -> None:
        logger.log(metrics, iteration)
        history.append(metrics, iteration=iteration)

    def record_video(iteration: int, weights: WeightsFn) -> None:
        every = settings.logger.video_every
        if not (videos and every and iteration % every == 0):
            return
        policy = Policy(spec.network)
        policy.load_state_dict(weights())
        path = out / "videos" / f"match_{iteration:08d}.mp4"
        record_policy_match(policy, VIDEO_OPPONENT, params=spec.env, path=path, seed=spec.seed)
        logger.log_video(VIDEO, path, iteration, caption=f"policy vs {VIDEO_OPPONENT}")

    with (
        logger,
        build_runner(
            settings, hooks=Hooks(row=log_row, update=record_video), clock=clock, config=config
        ) as runner,
        Interrupts() as interrupts,  # after Ray's start, which sets handlers of its own
    ):
        if resume_from is not None and resumed is not None:
            runner.resume(resumed)
            dropped = history.keep_until(runner.learner.version)
            log.info(
                "resumed from %s at iteration %d%s",
                checkpoint_file(resume_from, resumed),
                runner.learner.version,
                f" ({dropped} rows of later updates dropped from {METRICS_FILE})"
                if dropped
                else "",
            )
        try:
            runner.run(settings.iterations, stop=lambda: interrupts.requested)
        except Interrupted as signal_:
            raise stopped(settings, signal_.signum, how="at once (a second signal)") from None
        except ProcessesStopped as error:
            if interrupts.signum is None:
                raise
            raise stopped(
                settings, interrupts.signum, how=f"before its update ended ({error})"
            ) from None
        if runner.stopped:
            assert interrupts.signum is not None
            raise stopped(settings, interrupts.signum, how="after its update in progress")
        iteration = runner.learner.version
        checkpoint = runner.save()
        final = runner.final_evaluation
        assert final is not None, "a run that was not stopped ends with its final evaluation"
        results = final.results
        write_eval_tables(results, out)
        logger.log_table(EVAL_TABLE, EVAL_COLUMNS, eval_rows(results), iteration)

        if videos:
            policy = Policy(spec.network)
            policy.load_state_dict(runner.learner.weights())
            match = record_policy_game(policy, VIDEO_OPPONENT, params=spec.env, seed=spec.seed)
            write_video(render_recording(match), out / VIDEO_FILE)
            match.save(out / RECORDING_FILE)
            write_viewer(match, out / VIEWER_FILE)
            logger.log_video(
                VIDEO, out / VIDEO_FILE, iteration, caption=f"policy vs {VIDEO_OPPONENT}"
            )
    return TrainResult(iteration, results, checkpoint, logger.run_dir, videos)


# -- the evaluation table ------------------------------------------------------------------


def eval_rows(results: Mapping[str, EvalResult]) -> list[list[Any]]:
    """One row per opponent, in `EVAL_COLUMNS` order."""
    return [
        [
            name,
            r.games,
            r.wins,
            r.draws,
            r.losses,
            r.score,
            r.score_stderr,
            r.goals_for,
            r.goals_against,
            r.voided,
        ]
        for name, r in results.items()
    ]


def format_eval_table(results: Mapping[str, EvalResult]) -> str:
    """A Markdown table: opponent, games, W/D/L, score ± s.e., goals for and against."""
    lines = [
        "| opponent | games | W / D / L | score ± s.e. | goals for | goals against |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, r in results.items():
        lines.append(
            f"| {name} | {r.games} | {r.wins} / {r.draws} / {r.losses} "
            f"| {r.score:.3f} ± {r.score_stderr:.3f} | {r.goals_for:.2f} | {r.goals_against:.2f} |"
        )
    voided = {name: r.voided for name, r in results.items() if r.voided}
    if voided:
        lines.append("")
        lines.append(
            "Void (cut short by server faults, replayed, not counted): "
            + ", ".join(f"{n} against {name}" for name, n in voided.items())
        )
    return "\n".join(lines)


def write_eval_tables(results: Mapping[str, EvalResult], out_dir: Path) -> None:
    """`eval.md` (Markdown, score = mean outcome: win 1, draw 0.5, loss 0) and `eval.csv`."""
    note = "\nscore: mean game outcome of the policy (home), win 1, draw 0.5, loss 0\n"
    (out_dir / EVAL_MD).write_text(format_eval_table(results) + "\n" + note)
    with (out_dir / EVAL_CSV).open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(EVAL_COLUMNS)
        writer.writerows(eval_rows(results))


def sync_command(run_dir: Path) -> str:
    """`wandb sync` of an offline run: all its parts (one folder per resume) as one run."""
    run_id = run_dir.name.rsplit("-", 1)[-1]
    parts = sorted(run_dir.parent.glob(f"offline-run-*-{run_id}"))
    if len(parts) <= 1:
        return f"wandb sync {run_dir}"
    return f"wandb sync --id {run_id} {run_dir.parent}/offline-run-*-{run_id}"


def report(settings: TrainSettings, result: TrainResult, seconds: float) -> str:
    """What a run prints at the end: the evaluation table and where every file went."""
    out = settings.out_dir.resolve()
    n_home, n_away = settings.spec.env.team_sizes

    def inside(path: Path | None) -> str:
        return "-" if path is None else os.path.relpath(path.resolve(), out)

    rows = [
        ("checkpoint", inside(result.checkpoint)),
        ("evaluation", f"{EVAL_MD}, {EVAL_CSV}"),
        ("video", f"{VIDEO_FILE} (policy vs {VIDEO_OPPONENT})" if result.video else "-"),
        ("replay", f"{VIEWER_FILE} (open in a browser), {RECORDING_FILE}" if result.video else "-"),
        ("metrics", METRICS_FILE),
        ("wandb", inside(result.wandb_run)),
        ("config", ".hydra/config.yaml"),
        ("log", "train.log"),
    ]
    lines = [
        f"{settings.name}: {n_home}v{n_away}, {result.iteration} iterations, "
        f"{seconds / 60:.1f} min. Final evaluation (score: win 1, draw 0.5, loss 0):",
        "",
        format_eval_table(result.results),
        "",
        f"Outputs in {out}/",
        *(f"  {key:<11} {value}" for key, value in rows),
    ]
    if result.wandb_run is not None and settings.logger.mode == "offline":
        lines.append(f"Upload the wandb run: {sync_command(result.wandb_run)}")
    return "\n".join(lines)


@hydra.main(version_base="1.3", config_path=str(CONFIG_DIR), config_name="config")
def main(cfg: DictConfig) -> None:
    begin = time.perf_counter()

    def work() -> str:
        settings = schema.build(cfg)
        config = OmegaConf.to_container(cfg, resolve=True)
        result = train(settings, config=config)  # type: ignore[arg-type]
        return report(settings, result, time.perf_counter() - begin)

    run_command(work, out_dir=Path(cfg.out_dir))


if __name__ == "__main__":
    if (moved := schema.moved_key(sys.argv[1:])) is not None:
        sys.exit(f"config error: {moved}")
    main()
