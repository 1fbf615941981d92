"""`LocalRunner`: the whole training loop in one process, for tests, debugging and small runs.

    spec = ExperimentSpec(env=EnvParams.for_team_size(1), opponent=FixedConfig("random"))
    history = LocalRunner(spec).run(iterations=50)  # collect -> update -> evaluate -> checkpoint

It wires the same objects the Ray system wraps as actors (rollout workers, here called one
after another, one learner, one league manager) and shares with `RayRunner` what is not
about processes: `Checkpointer` (files and their keys), `RunClock` and `Deadline` (the
wall-clock budget), `collect_fragment` (one worker's fragment against the league's pick).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from league import LeagueManager
from league.store import SnapshotError
from mappo import metrics as M
from mappo.checkpoint import CheckpointError, load_checkpoint, save_checkpoint, with_config
from mappo.evaluation.contestants import load_eval_opponents
from mappo.evaluation.games import evaluate
from mappo.learner import Learner
from mappo.rollout import RolloutWorker, collect_fragment
from mappo.spec import ExperimentSpec, RunConfig
from mappo.trajectory import Trajectory

log = logging.getLogger(__name__)

LogFn = Callable[[dict[str, float], int], None]

# the keys of a runner's checkpoint (`state_dict`), the same for both runners
LEARNER_KEY = "learner"  # `Learner.state_dict()`
LEAGUE_KEY = "league"  # `LeagueManager.state_dict()` (snapshots as file references)
WORKERS_KEY = "workers"  # the rollout workers' states, one per worker
CLOCK_KEY = "seconds"  # the run's wall-clock seconds so far (`RunClock`)


class RunClock:
    """Wall-clock seconds of a run over all the processes that ran it: a resumed run goes
    on from its checkpoint's count (`set`), so budgets and curves span the resumes.

        clock = RunClock()          # 0 now
        clock.seconds()             # seconds since, plus what was set
    """

    def __init__(self, *, now: Callable[[], float] = time.monotonic) -> None:
        self._now = now
        self._start = now()

    def seconds(self) -> float:
        return self._now() - self._start

    def set(self, seconds: float) -> None:
        """Continue from `seconds` (a checkpoint's count)."""
        self._start = self._now() - float(seconds)


class Deadline:
    """When a run's wall-clock budget (`RunConfig.max_minutes`) is spent on its clock.

        deadline = Deadline(run.max_minutes, clock.seconds)     # None never expires
        while version < iterations and not deadline.expired():
            iterate()

    The budget is the run's, resumes included: a run resumed after 50 of its 60 minutes
    trains 10 more (raise `run.max_minutes` to go on). The check is between iterations: the
    iteration running when the budget ends finishes, so a run overshoots by at most one
    iteration (and its evaluation and checkpoint).
    """

    def __init__(self, minutes: float | None, seconds: Callable[[], float]) -> None:
        self.minutes = minutes
        self.seconds = seconds

    def expired(self) -> bool:
        return self.minutes is not None and self.seconds() >= 60.0 * self.minutes

    def log_if_expired(self) -> None:
        if self.expired():
            log.info(
                "wall-clock budget of %s minutes spent (%.1f minutes run)",
                self.minutes,
                self.seconds() / 60.0,
            )


def run_progress(
    version: int, iterations: int | None, seconds: float, max_minutes: float | None
) -> float:
    """The fraction of a run spent, in [0, 1]: by updates (`version` of `iterations`) or by
    wall clock (`seconds` of `max_minutes`), whichever is further on; 0 with neither bound.
    It drives the learning-rate schedule (`PPOConfig.lr_at`), so a resumed run, whose
    version and clock come from its checkpoint, goes on where it stopped.

        run_progress(50, 100, 600.0, 60.0)   # 0.5: half the updates, a sixth of the hour
    """
    spent = 0.0
    if iterations:
        spent = version / iterations
    if max_minutes:
        spent = max(spent, seconds / (60.0 * max_minutes))
    return min(spent, 1.0)


class Checkpointed(Protocol):
    """A runner as its `Checkpointer` sees it."""

    @property
    def version(self) -> int: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


class Checkpointer:
    """A runner's checkpoint files: `out_dir/checkpoints/checkpoint_<version>.pt` with the
    resolved run config (`config`), the newest `keep` kept; league snapshots under
    `out_dir/snapshots` (checkpoints refer to those files). Without `out_dir` nothing is
    written."""

    def __init__(
        self, out_dir: str | Path | None, *, keep: int, config: dict[str, Any] | None = None
    ) -> None:
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.keep = keep
        self.config = config  # the resolved run config, saved in every checkpoint

    @property
    def checkpoint_dir(self) -> Path | None:
        return self.out_dir / "checkpoints" if self.out_dir is not None else None

    @property
    def snapshot_dir(self) -> Path | None:
        """Where a league writes its snapshots."""
        return self.out_dir / "snapshots" if self.out_dir is not None else None

    def save(self, runner: Checkpointed) -> Path | None:
        """Write `runner.state_dict()` as the checkpoint of its version."""
        if self.checkpoint_dir is None:
            return None
        state = with_config(runner.state_dict(), self.config)
        return save_checkpoint(self.checkpoint_dir, runner.version, state, keep=self.keep)

    @staticmethod
    def resume(runner: Checkpointed, path: str | Path) -> None:
        """`runner` continues from a checkpoint file or directory (the newest file in it);
        files of either runner load in both. A league snapshot file it refers to that is
        gone or damaged is a `CheckpointError`."""
        try:
            runner.load_state_dict(load_checkpoint(path))
        except SnapshotError as error:
            raise CheckpointError(f"{path}: {error}") from None


def load_worker_states(
    workers: Sequence[Any], states: Sequence[dict[str, Any] | None] | None, *, load: Callable
) -> None:
    """`load(worker, state)` for each worker, when the checkpoint has one state per worker.

    A checkpoint without worker states (older files) or of a run with another number of
    workers leaves the workers' fresh games as they are (the run goes on, not bit-exactly);
    so does a `None` state (a Ray worker that had delivered no fragment).
    """
    if states is None or len(states) != len(workers):
        log.warning(
            "the checkpoint has %s worker states for %d workers: the workers start new games",
            "no" if states is None else len(states),
            len(workers),
        )
        return
    for worker, state in zip(workers, states, strict=True):
        if state is not None:
            load(worker, state)


def merge_worker_metrics(per_worker: list[dict[str, float]]) -> dict[str, float]:
    """One value per metric over workers: games add up, the rest is averaged."""
    merged: dict[str, float] = {}
    for key in {key for metrics in per_worker for key in metrics}:
        values = [metrics[key] for metrics in per_worker if key in metrics]
        merged[key] = float(sum(values)) if key == M.WORKER_GAMES else float(np.mean(values))
    return merged


class LocalRunner:
    """Workers, learner and league in this process; `spec` defines the run.

    `out_dir`: where checkpoints and league snapshots go (None: nowhere); `config`: the
    resolved run config, saved with every checkpoint; `device`: the learner's; `init`: a
    learner state dict to start the policy and critic from (`Learner`); `clock`: the run's
    clock (a resumed run sets it from the checkpoint); `log_fn(metrics, iteration)` after
    every iteration.
    """

    def __init__(
        self,
        spec: ExperimentSpec,
        *,
        out_dir: str | Path | None = None,
        config: dict[str, Any] | None = None,
        device: str | None = None,
        init: Mapping[str, Any] | None = None,
        clock: RunClock | None = None,
        log_fn: LogFn | None = None,
    ) -> None:
        self.spec = spec
        self.run_config: RunConfig = spec.run
        self.checkpoints = Checkpointer(out_dir, keep=spec.run.keep_checkpoints, config=config)
        self.clock = clock or RunClock()
        self.log_fn = log_fn
        self.learner = Learner.from_spec(spec, device=device, init=init)
        self.league = LeagueManager.from_config(
            spec.opponent, seed=spec.seed, snapshot_dir=self.checkpoints.snapshot_dir
        )
        self.league.on_learner_update(self.learner.weights(), self.learner.version)
        self.workers = [RolloutWorker.from_spec(spec, i) for i in range(spec.rollout.num_workers)]
        self.eval_opponents = load_eval_opponents(spec.run.eval_opponents, spec.simulator)
        self.iterations: int | None = None  # the run's updates, once `run` is called

    @property
    def version(self) -> int:
        """The learner's version (updates done)."""
        return self.learner.version

    def collect(self) -> tuple[list[Trajectory], dict[str, float]]:
        """One fragment from every worker, each against an opponent the league picks."""
        weights, version = self.learner.weights(), self.learner.version
        trajectories: list[Trajectory] = []
        per_worker: list[dict[str, float]] = []
        for worker in self.workers:
            worker.set_weights(weights, version)
            fragment, worker_metrics = collect_fragment(
                worker, self.league, shaping=self.learner.shaping
            )
            trajectories.extend(fragment)
            per_worker.append(worker_metrics)
        return trajectories, merge_worker_metrics(per_worker)

    def iterate(self) -> dict[str, float]:
        """collect -> update -> (evaluate) -> (checkpoint); returns the iteration's metrics."""
        begin = time.perf_counter()
        trajectories, metrics = self.collect()
        collected = time.perf_counter()
        progress = run_progress(
            self.learner.version, self.iterations, self.clock.seconds(), self.run_config.max_minutes
        )
        metrics.update(self.learner.update(trajectories, progress))
        self.league.on_learner_update(self.learner.weights(), self.learner.version)
        metrics.update(self.league.metrics())
        steps = sum(t.agent_steps for t in trajectories)
        metrics[M.AGENT_STEPS_PER_S] = steps / (time.perf_counter() - begin)
        metrics[M.LEARNER_BUSY] = (time.perf_counter() - collected) / (time.perf_counter() - begin)
        iteration = self.learner.version
        run = self.run_config
        if run.eval_every and iteration % run.eval_every == 0:
            metrics.update(self.evaluate())
        if run.checkpoint_every and iteration % run.checkpoint_every == 0:
            self.save()
        if self.log_fn is not None:
            self.log_fn(metrics, iteration)
        log.info(
            "iteration %d: %.0f agent-steps/s, policy loss %.4f, value loss %.4f",
            iteration,
            metrics[M.AGENT_STEPS_PER_S],
            metrics.get(M.POLICY_LOSS, float("nan")),
            metrics.get(M.VALUE_LOSS, float("nan")),
        )
        return metrics

    def run(self, iterations: int) -> list[dict[str, float]]:
        """Iterate until the learner reaches `iterations` updates (resumed runs continue) or
        the run's clock passes `run.max_minutes`, whichever comes first."""
        history = []
        self.iterations = iterations
        deadline = Deadline(self.run_config.max_minutes, self.clock.seconds)
        while self.learner.version < iterations and not deadline.expired():
            history.append(self.iterate())
        deadline.log_if_expired()
        return history

    def evaluate(self, games: int | None = None) -> dict[str, float]:
        """`eval/<team>/*` against every evaluation opponent."""
        metrics: dict[str, float] = {}
        eval_policy = self.workers[0].policy  # a CPU copy; the learner's stays on its device
        eval_policy.load_state_dict(self.learner.weights())
        for opponent in self.eval_opponents:
            result = evaluate(
                eval_policy,
                opponent.who,
                games=games or self.run_config.eval_games,
                params=self.spec.env,
                seed=self.spec.seed + self.learner.version,
                simulator=self.spec.simulator,
            )
            metrics.update(result.as_metrics(opponent.label))
        return metrics

    # -- checkpoints ---------------------------------------------------------------------

    def save(self) -> Path | None:
        """Write the checkpoint of the learner's version (None without `out_dir`)."""
        return self.checkpoints.save(self)

    def resume(self, path: str | Path) -> None:
        """Continue from a checkpoint file or folder (`Checkpointer.resume`)."""
        self.checkpoints.resume(self, path)

    def state_dict(self) -> dict[str, Any]:
        """Learner, league, the workers' games in progress and the run's clock: resuming
        from it continues the run exactly as if it had not stopped."""
        return {
            LEARNER_KEY: self.learner.state_dict(),
            LEAGUE_KEY: self.league.state_dict(),
            WORKERS_KEY: [worker.state_dict() for worker in self.workers],
            CLOCK_KEY: self.clock.seconds(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.learner.load_state_dict(state[LEARNER_KEY])
        self.league.load_state_dict(state[LEAGUE_KEY])
        load_worker_states(self.workers, state.get(WORKERS_KEY), load=RolloutWorker.load_state_dict)
        if CLOCK_KEY in state:  # older checkpoints have none: the clock counts from now on
            self.clock.set(state[CLOCK_KEY])

    def close(self) -> None:
        """Stop the workers' simulator processes (rcssservers); football_env has none."""
        for worker in self.workers:
            worker.close()

    def __enter__(self) -> LocalRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
