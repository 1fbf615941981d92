"""`RayRunner`: the training loop of `LocalRunner` (`mappo.loop.schedule.TrainingLoop`) over Ray
actors, with the same surface.

    with RayRunner(spec, RaySystemConfig()) as runner:       # spec: an `ExperimentSpec`
        history = runner.run(iterations=1000)  # gather fragments -> update -> evaluate -> save

The rollout workers (`spec.rollout.num_workers` actors) never wait for the learner: their
collect calls are kept in flight by a `WorkerPool`, and the learner takes the freshest
fragments that are ready. Evaluations are Ray tasks beside the training; each is logged in
the row of the update during which it finished, naming the update it measured. See the
package docstring for the whole data flow.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import ray
from ray.actor import ActorHandle
from ray.exceptions import ObjectLostError

from mappo.config.spec import ExperimentSpec
from mappo.config.system import RaySystemConfig
from mappo.distributed.actors import (
    Published,
    UpdateResult,
)
from mappo.distributed.evaluations import EvaluationTasks
from mappo.distributed.pool import Fragment, WorkerPool
from mappo.distributed.session import LearnerView, node_answers, store_metrics
from mappo.distributed.system import RayActors
from mappo.evaluation.contestants import load_eval_opponents
from mappo.logs import metrics as M
from mappo.logs.metrics import POLICY_LAG_MAX
from mappo.loop.interrupts import ProcessesStopped
from mappo.loop.local import load_worker_states, merge_worker_metrics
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

NODES_TIMEOUT_S = 10.0  # a stopping run's cluster that does not answer this fast is gone


class RayRunner(TrainingLoop):
    """Rollout worker actors, one learner actor and one league actor, driven from here.

    Arguments as `LocalRunner`'s, plus `system`: where the cluster is and how the learner is
    fed (the number of workers is the experiment's, `spec.rollout.num_workers`).
    """

    def __init__(
        self,
        spec: ExperimentSpec,
        system: RaySystemConfig | None = None,
        *,
        out_dir: str | Path | None = None,
        config: dict[str, Any] | None = None,
        device: str | None = None,
        init: Mapping[str, Any] | None = None,
        clock: RunClock | None = None,
        hooks: Hooks = NO_HOOKS,
    ) -> None:
        super().__init__(spec, out_dir=out_dir, config=config, clock=clock, hooks=hooks)
        self.system = system = system or RaySystemConfig()
        self.eval_opponents = load_eval_opponents(spec.run.eval_opponents, spec.simulator)
        self._last_end: float | None = None  # when the previous iteration ended
        self.learner_seconds = 0.0  # summed `UpdateResult.seconds`
        self.actors = RayActors(
            spec, system, snapshot_dir=self.checkpoints.snapshot_dir, device=device, init=init
        )
        self.league, self.learner_actor = self.actors.league, self.actors.learner
        self.pool, self.worker_cpus = self.actors.pool, self.actors.worker_cpus
        try:
            self._evaluations: EvaluationTasks | None = EvaluationTasks(spec, self.eval_opponents)
        except BaseException:
            self.close()
            raise

    # -- the learner, as far as the driver knows it ------------------------------------------

    @property
    def _published(self) -> Published:
        return self.actors.published

    @property
    def learner(self) -> LearnerView:
        """`version`, `shaping`, `weights()`, `state_dict()`, as `LocalRunner.learner` has them."""
        return LearnerView(self.learner_actor, lambda: self.actors.published)

    @property
    def version(self) -> int:
        """The learner's version (updates done), as last published."""
        return self.actors.published.version

    @property
    def workers(self) -> list[ActorHandle]:
        """The rollout worker actors, by slot."""
        return self.pool.workers if self.pool is not None else []

    @property
    def _pool(self) -> WorkerPool:
        assert self.pool is not None, "the runner started its workers"
        return self.pool

    # -- the loop ------------------------------------------------------------------------

    def _update(self, progress: float) -> dict[str, float]:
        """gather -> update (the workers keep collecting); the iteration's metrics."""
        pool = self._pool
        begin = self._last_end if self._last_end is not None else time.perf_counter()
        collected_before = pool.collected_agent_steps
        batch, result = self._learn(pool, progress)
        self.actors.published = result.published
        self.learner_seconds += result.seconds
        self.league.on_learner_update.remote(result.published.weights, self.version)
        league_metrics = self.league.metrics.remote()  # runs after on_learner_update
        metrics = dict(result.metrics)
        metrics.update(merge_worker_metrics([f.info.metrics for f in batch]))
        metrics.update(ray.get(league_metrics))
        lags = [self.version - 1 - f.info.policy_version for f in batch]
        end = time.perf_counter()
        metrics[POLICY_LAG_MAX] = float(max(lags))
        metrics.update(pool.metrics())
        metrics[M.AGENT_STEPS_PER_S] = (pool.collected_agent_steps - collected_before) / (
            end - begin
        )
        metrics[M.LEARNER_BUSY] = result.seconds / (end - begin)
        metrics.update(store_metrics(batch))
        self._last_end = end
        log.info(
            "iteration %d: %.0f agent-steps/s collected, learner busy %.0f%%, lag %.1f",
            self.version,
            metrics[M.AGENT_STEPS_PER_S],
            100 * metrics[M.LEARNER_BUSY],
            metrics[M.POLICY_LAG],
        )
        return metrics

    def _learn(self, pool: WorkerPool, progress: float) -> tuple[list[Fragment], UpdateResult]:
        """A batch and the learner's update on it, the workers collecting meanwhile. A batch
        with a fragment lost with its node fails before the learner changes anything: the
        pool drops it (`WorkerPool.lose`) and the update is made on the next batch."""
        while True:
            batch = pool.gather(
                learner_version=self.version, max_policy_lag=self.system.max_policy_lag
            )
            update = self.learner_actor.update.remote([f.trajectories for f in batch], progress)
            while not pool.wait(until=update, check=self._check_cluster):
                pass
            try:
                return batch, ray.get(update)
            except ObjectLostError as error:  # the learner's error, as an instance of its cause
                log.warning(
                    "an update's fragments were lost with their node (%s); dropping its "
                    "batch of %d fragments",
                    type(error).__name__,
                    len(batch),
                )
                pool.lose(batch)

    def _check_cluster(self) -> None:
        """While a stop waits for the update in flight: a `ProcessesStopped` when this
        node is gone or the cluster does not answer within `NODES_TIMEOUT_S` (the signal
        reached Ray's own processes: the update will never finish)."""
        if self.stop_requested() and not node_answers(NODES_TIMEOUT_S):
            self.actors.node_lost = True
            raise ProcessesStopped("the signal stopped Ray's own processes too")

    # -- evaluation: tasks beside the training ------------------------------------------------

    def _start_evaluation(self, games: int) -> None:
        assert self._evaluations is not None, "the runner started its evaluations"
        self._evaluations.start(
            self._published.weights,
            iteration=self.version,
            seconds=self.clock.seconds(),
            games=games,
        )

    def _finished_evaluations(self, *, wait: bool) -> list[Evaluation]:
        return self._evaluations.finished(wait=wait) if self._evaluations is not None else []

    # -- checkpoints ---------------------------------------------------------------------

    def weights(self) -> dict[str, Any]:
        return self.learner.weights()

    def state_dict(self) -> dict[str, Any]:
        """Learner, league, workers and clock, the layout of `LocalRunner.state_dict`.

        A worker's state is the one after its newest fragment that reached the driver (the
        fragment in flight is lost on resume; collection is asynchronous, so a resumed run
        goes on from the same games, not bit-exactly). A worker with no fragment yet, or a
        replaced one, has `None`: it starts new games on resume.
        """
        learner, league = ray.get(
            [self.learner_actor.state_dict.remote(), self.league.state_dict.remote()]
        )
        workers = self._pool.saved_states()
        return {
            LEARNER_KEY: learner,
            LEAGUE_KEY: league,
            WORKERS_KEY: workers,
            CLOCK_KEY: self.clock.seconds(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore the workers' games, learner, league and clock; fragments of the old
        policy are discarded.

        The workers go first: each load runs after the worker's collect in flight, and
        waiting for those collects lets them report their games to the league before the
        league's table is restored over them.
        """
        pool = self._pool
        loads: list[ray.ObjectRef] = []
        load_worker_states(
            pool.workers,
            state.get(WORKERS_KEY),
            load=lambda worker, saved: loads.append(worker.load_state.remote(saved)),
        )
        ray.get(loads)
        ray.wait(list(pool.inflight), num_returns=len(pool.inflight))
        ray.get(
            [
                self.learner_actor.load_state_dict.remote(state[LEARNER_KEY]),
                self.league.load_state_dict.remote(state[LEAGUE_KEY]),
            ]
        )
        self.actors.published = ray.get(self.learner_actor.publish.remote())
        pool.restart()
        if CLOCK_KEY in state:  # older checkpoints have none: the clock counts from now on
            self.clock.set(state[CLOCK_KEY])

    # -- shutdown ------------------------------------------------------------------------

    def close(self) -> None:
        """Kill the actors, give their reservation back, and shut Ray down if this runner
        started or joined it (`RayActors.close`). A second call does nothing."""
        self._evaluations = None
        self.actors.close()

    def __enter__(self) -> RayRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
