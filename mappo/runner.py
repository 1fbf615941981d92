"""`LocalRunner`: the whole training loop in one process, for tests, debugging and small runs.

    runner = LocalRunner(env_params=EnvParams.for_team_size(1), opponent=FixedConfig("random"))
    history = runner.run(iterations=50)      # collect -> update -> evaluate -> checkpoint

It wires the same objects the Ray system wraps as actors: rollout workers (here called one
after another), one learner, one league manager.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from football_env.params import EnvParams
from league import LeagueManager, SchemeConfig, SelfPlayConfig
from league.store import SnapshotError
from mappo import metrics as M
from mappo.checkpoint import CheckpointError, load_checkpoint, save_checkpoint, with_config
from mappo.config import NetworkConfig, PPOConfig
from mappo.curriculum import CurriculumConfig
from mappo.evaluation import evaluate
from mappo.learner import Learner
from mappo.rollout import RolloutWorker
from mappo.simulator import SimulatorConfig
from mappo.trajectory import Trajectory

log = logging.getLogger(__name__)

LogFn = Callable[[dict[str, float], int], None]


@dataclass(frozen=True)
class RunConfig:
    """How much to collect per update, and when to evaluate and checkpoint."""

    num_workers: int = 1
    games_per_worker: int = 16
    fragment_length: int = 400
    chunk_length: int = 25
    both_sides: bool = False  # self-play: learn from both teams' experience
    eval_every: int = 10  # iterations; 0 disables
    eval_games: int = 50
    eval_opponents: tuple[str, ...] = ("random", "naive", "teamwork")
    checkpoint_every: int = 10  # iterations; 0 disables
    keep_checkpoints: int = 3
    max_minutes: float | None = None  # wall-clock budget of `run` (this process); None: none

    def __post_init__(self) -> None:
        for name in ("num_workers", "games_per_worker", "fragment_length", "chunk_length"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"run.{name} must be a positive int, got {value!r}")
        if self.fragment_length % self.chunk_length:
            raise ValueError(
                f"run.fragment_length ({self.fragment_length}) must be a multiple of "
                f"run.chunk_length ({self.chunk_length})"
            )
        if self.max_minutes is not None and not self.max_minutes > 0:
            raise ValueError(f"run.max_minutes must be > 0 or null, got {self.max_minutes}")


class Deadline:
    """When a run's wall-clock budget (`RunConfig.max_minutes`) is spent.

        deadline = Deadline(run.max_minutes)     # starts now; None never expires
        while version < iterations and not deadline.expired():
            iterate()

    The check is between iterations: the iteration running when the budget ends finishes,
    so a run overshoots by at most one iteration (and its evaluation and checkpoint).
    """

    def __init__(self, minutes: float | None, *, clock: Callable[[], float] = time.monotonic):
        self.clock = clock
        self.end = None if minutes is None else clock() + 60.0 * minutes

    def expired(self) -> bool:
        return self.end is not None and self.clock() >= self.end


WORKERS_KEY = "workers"  # checkpoint key of the rollout workers' states, one per worker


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


def _load_worker(worker: RolloutWorker, state: dict[str, Any]) -> None:
    worker.load_state_dict(state)


def merge_worker_metrics(per_worker: list[dict[str, float]]) -> dict[str, float]:
    """One value per metric over workers: games add up, the rest is averaged."""
    merged: dict[str, float] = {}
    for key in {key for metrics in per_worker for key in metrics}:
        values = [metrics[key] for metrics in per_worker if key in metrics]
        merged[key] = float(sum(values)) if key == M.WORKER_GAMES else float(np.mean(values))
    return merged


class Checkpoints:
    """Checkpoint files of a runner (`LocalRunner`, `RayRunner`): written under
    `out_dir/checkpoints` with the run config, the last `run_config.keep_checkpoints` kept."""

    out_dir: Path | None
    run_config: RunConfig
    config: dict[str, Any] | None  # the resolved run config, saved in every checkpoint

    @property
    def checkpoint_dir(self) -> Path | None:
        return self.out_dir / "checkpoints" if self.out_dir is not None else None

    @property
    def snapshot_dir(self) -> Path | None:
        """Where a league writes its snapshots (checkpoints refer to the files)."""
        return self.out_dir / "snapshots" if self.out_dir is not None else None

    def save(self) -> Path | None:
        """Write the runner's `state_dict` as the checkpoint of its learner's version."""
        if self.checkpoint_dir is None:
            return None
        return save_checkpoint(
            self.checkpoint_dir,
            self._version(),
            with_config(self.state_dict(), self.config),
            keep=self.run_config.keep_checkpoints,
        )

    def resume(self, path: str | Path) -> None:
        """Continue from a checkpoint file or directory (the newest file in it); files of
        either runner load in both. A league snapshot file it refers to that is gone or
        damaged is a `CheckpointError`."""
        try:
            self.load_state_dict(load_checkpoint(path))
        except SnapshotError as error:
            raise CheckpointError(f"{path}: {error}") from None

    def _version(self) -> int:
        raise NotImplementedError

    def state_dict(self) -> dict[str, Any]:
        raise NotImplementedError

    def load_state_dict(self, state: dict[str, Any]) -> None:
        raise NotImplementedError


class LocalRunner(Checkpoints):
    def __init__(
        self,
        *,
        env_params: EnvParams,
        network: NetworkConfig | None = None,
        ppo: PPOConfig | None = None,
        curriculum: CurriculumConfig | None = None,
        opponent: SchemeConfig | None = None,
        run: RunConfig | None = None,
        out_dir: str | Path | None = None,
        seed: int = 0,
        device: str | None = None,
        log_fn: LogFn | None = None,
        simulator: SimulatorConfig | None = None,
        init: Mapping[str, Any] | None = None,
    ) -> None:
        """`init`: a learner state dict to start the policy and critic from (`Learner`)."""
        self.env_params = env_params
        self.simulator = simulator
        self.run_config = run = run or RunConfig()
        self.network = network or NetworkConfig()
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.seed = seed
        self.log_fn = log_fn
        self.config: dict[str, Any] | None = None  # the resolved run config, saved in checkpoints
        self.learner = Learner(
            network=self.network,
            ppo=ppo,
            curriculum=curriculum,
            device=device,
            seed=seed,
            init=init,
        )
        self.league = LeagueManager.from_config(
            opponent or SelfPlayConfig(), seed=seed, snapshot_dir=self.snapshot_dir
        )
        self.league.on_learner_update(self.learner.weights(), self.learner.version)
        self.workers = [
            RolloutWorker(
                env_params=env_params,
                num_games=run.games_per_worker,
                network=self.network,
                fragment_length=run.fragment_length,
                chunk_length=run.chunk_length,
                both_sides=run.both_sides,
                seed=seed * 1000 + i,
                worker_id=i,
                simulator=simulator,
            )
            for i in range(run.num_workers)
        ]

    def _version(self) -> int:
        return self.learner.version

    def collect(self) -> tuple[list[Trajectory], dict[str, float]]:
        """One fragment from every worker, each against an opponent the league picks."""
        weights, version = self.learner.weights(), self.learner.version
        trajectories: list[Trajectory] = []
        per_worker: list[dict[str, float]] = []
        for worker in self.workers:
            served = self.league.fetch_weights(self.league.sample().opponent_id)
            worker.set_opponent(served.choice, served.weights)
            worker.set_weights(weights, version)
            worker.set_shaping(self.learner.shaping)
            fragment, worker_metrics = worker.collect()
            self.league.record(fragment[0].results)  # the home side's view of each game
            trajectories.extend(fragment)
            per_worker.append(worker_metrics)
        return trajectories, merge_worker_metrics(per_worker)

    def iterate(self) -> dict[str, float]:
        """collect -> update -> (evaluate) -> (checkpoint); returns the iteration's metrics."""
        begin = time.perf_counter()
        trajectories, metrics = self.collect()
        collected = time.perf_counter()
        metrics.update(self.learner.update(trajectories))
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
        `run.max_minutes` have passed since this call, whichever comes first."""
        history = []
        deadline = Deadline(self.run_config.max_minutes)
        while self.learner.version < iterations and not deadline.expired():
            history.append(self.iterate())
        if deadline.expired():
            log.info("wall-clock budget of %s minutes spent", self.run_config.max_minutes)
        return history

    def evaluate(self, games: int | None = None) -> dict[str, float]:
        """`eval/<team>/*` against every evaluation opponent."""
        metrics: dict[str, float] = {}
        eval_policy = self.workers[0].policy  # a CPU copy; the learner's stays on its device
        eval_policy.load_state_dict(self.learner.weights())
        for opponent in self.run_config.eval_opponents:
            result = evaluate(
                eval_policy,
                opponent,
                games=games or self.run_config.eval_games,
                params=self.env_params,
                seed=self.seed + self.learner.version,
                simulator=self.simulator,
            )
            metrics.update(result.as_metrics(opponent))
        return metrics

    # -- checkpoints ---------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """Learner, league and the workers' games in progress: resuming from it continues
        the run exactly as if it had not stopped."""
        return {
            "learner": self.learner.state_dict(),
            "league": self.league.state_dict(),
            WORKERS_KEY: [worker.state_dict() for worker in self.workers],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.learner.load_state_dict(state["learner"])
        self.league.load_state_dict(state["league"])
        load_worker_states(self.workers, state.get(WORKERS_KEY), load=_load_worker)

    def close(self) -> None:
        """Stop the workers' simulator processes (rcssservers); football_env has none."""
        for worker in self.workers:
            worker.close()

    def __enter__(self) -> LocalRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
