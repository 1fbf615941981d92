"""`LocalRunner`: the whole training loop in one process, for tests, debugging and small runs.

    spec = ExperimentSpec(env=EnvParams.for_team_size(1), opponent=FixedConfig("random"))
    history = LocalRunner(spec).run(iterations=50)  # collect -> update -> evaluate -> checkpoint

It wires the same objects the Ray system wraps as actors (rollout workers, here called one
after another, one learner, one league manager) and shares with `RayRunner` what is not
about processes: the loop and its schedule (`mappo.loop.schedule.TrainingLoop`: evaluations,
checkpoints, logging, the wall-clock budget), `Checkpointer` (files and their keys) and
`collect_fragment` (one worker's fragment against the league's pick).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from league import LeagueManager, make_scheme
from mappo.algorithm.learner import Learner
from mappo.algorithm.rollout import RolloutWorker, collect_fragment
from mappo.algorithm.trajectory import Trajectory
from mappo.config.spec import ExperimentSpec
from mappo.evaluation.contestants import load_eval_opponents
from mappo.evaluation.games import evaluate
from mappo.logs import metrics as M
from mappo.loop.schedule import (
    CLOCK_KEY,
    LEAGUE_KEY,
    LEARNER_KEY,
    NO_HOOKS,
    WORKERS_KEY,
    Evaluation,
    Hooks,
    RunClock,
    TrainingLoop,
)

log = logging.getLogger(__name__)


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


class LocalRunner(TrainingLoop):
    """Workers, learner and league in this process; `spec` defines the run.

    `out_dir`: where checkpoints and league snapshots go (None: nowhere); `config`: the
    resolved run config, saved with every checkpoint; `device`: the learner's; `init`: a
    learner state dict to start the policy and critic from (`Learner`); `clock`: the run's
    clock (a resumed run sets it from the checkpoint); `hooks`: what the caller does with
    every row and after every update (`Hooks`).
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
        hooks: Hooks = NO_HOOKS,
    ) -> None:
        super().__init__(spec, out_dir=out_dir, config=config, clock=clock, hooks=hooks)
        self.learner = Learner(spec, device=device, init=init)
        self.league = LeagueManager(
            make_scheme(spec.opponent, seed=spec.seed, snapshot_dir=self.checkpoints.snapshot_dir)
        )
        self.league.on_learner_update(self.learner.weights(), self.learner.version)
        self.workers = [RolloutWorker(spec, i) for i in range(spec.rollout.num_workers)]
        self.eval_opponents = load_eval_opponents(spec.run.eval_opponents, spec.simulator)
        self._evaluated: list[Evaluation] = []  # finished, not yet handed to the loop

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

    def _update(self, progress: float) -> dict[str, float]:
        """collect -> update; the iteration's metrics."""
        begin = time.perf_counter()
        trajectories, metrics = self.collect()
        collected = time.perf_counter()
        metrics.update(self.learner.update(trajectories, progress))
        self.league.on_learner_update(self.learner.weights(), self.learner.version)
        metrics.update(self.league.metrics())
        steps = sum(t.agent_steps for t in trajectories)
        metrics[M.AGENT_STEPS_PER_S] = steps / (time.perf_counter() - begin)
        metrics[M.LEARNER_BUSY] = (time.perf_counter() - collected) / (time.perf_counter() - begin)
        log.info(
            "iteration %d: %.0f agent-steps/s, policy loss %.4f, value loss %.4f",
            self.version,
            metrics[M.AGENT_STEPS_PER_S],
            metrics.get(M.POLICY_LOSS, float("nan")),
            metrics.get(M.VALUE_LOSS, float("nan")),
        )
        return metrics

    # -- evaluation: played here, at once -----------------------------------------------------

    def _start_evaluation(self, games: int) -> None:
        seconds = self.clock.seconds()
        eval_policy = self.workers[0].policy  # a CPU copy; the learner's stays on its device
        eval_policy.load_state_dict(self.learner.weights())
        results = {
            opponent.label: evaluate(
                eval_policy,
                opponent.who,
                games=games,
                params=self.spec.env,
                seed=self.spec.seed + self.version,
                simulator=self.spec.simulator,
            )
            for opponent in self.eval_opponents
        }
        self._evaluated.append(Evaluation(self.version, seconds, results))

    def _finished_evaluations(self, *, wait: bool) -> list[Evaluation]:
        finished, self._evaluated = self._evaluated, []
        return finished

    # -- checkpoints ---------------------------------------------------------------------

    def weights(self) -> dict[str, Any]:
        return self.learner.weights()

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
