"""`RayRunner`: the training loop of `LocalRunner` (`mappo.loop.TrainingLoop`) over Ray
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
import threading
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import ray
from ray.actor import ActorHandle
from ray.exceptions import ObjectLostError
from ray.util.placement_group import PlacementGroup

from league import make_scheme
from mappo import metrics as M
from mappo.distributed.actors import (
    Published,
    UpdateResult,
    start_league,
    start_learner,
    start_rollout_worker,
    submit_evaluation,
)
from mappo.distributed.config import RaySystemConfig
from mappo.distributed.pool import Fragment, WorkerPool
from mappo.distributed.reservation import (
    LEARNER_BUNDLE,
    alive_node_cpus,
    in_bundle,
    plan_resources,
    release,
    reserve,
    worker_bundle,
    worker_placement,
)
from mappo.distributed.session import LearnerView, connect, object_store_usage
from mappo.evaluation.contestants import load_eval_opponents
from mappo.loop import (
    CLOCK_KEY,
    LEAGUE_KEY,
    LEARNER_KEY,
    WORKERS_KEY,
    Evaluation,
    LogFn,
    ProcessesStopped,
    RunClock,
    TrainingLoop,
)
from mappo.metrics import (
    DROPPED_FRAGMENTS,
    LOST_FRAGMENTS,
    POLICY_LAG_MAX,
    WORKER_RESTARTS,
    WORKERS_DELIVERING,
)
from mappo.runner import load_worker_states, merge_worker_metrics
from mappo.spec import ExperimentSpec

log = logging.getLogger(__name__)

CLOSE_TIMEOUT_S = 60.0  # how long `close` lets the workers stop their simulators
NODES_TIMEOUT_S = 10.0  # a stopping run's cluster that does not answer this fast is gone


MIB = 1024 * 1024


def store_metrics(batch: list[Fragment]) -> dict[str, float]:
    """How large the batch's fragments are per agent-step, and the object store now."""
    metrics = {
        M.FRAGMENT_BYTES_PER_STEP: sum(f.info.nbytes for f in batch)
        / max(1, sum(f.info.agent_steps for f in batch))
    }
    usage = object_store_usage()
    if usage is not None:
        metrics[M.OBJECT_STORE_MIB] = usage.used_bytes / MIB
        metrics[M.OBJECT_STORE_OBJECTS] = float(usage.objects)
        metrics[M.OBJECT_STORE_SPILLED_MIB] = usage.spilled_bytes / MIB
    return metrics


@dataclass(frozen=True)
class PendingEvaluation:
    """An evaluation in flight: its tasks by opponent label, for the policy of update
    `iteration` (at `seconds` on the run's clock)."""

    iteration: int
    seconds: float
    refs: dict[str, ray.ObjectRef]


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
        log_fn: LogFn | None = None,
    ) -> None:
        super().__init__(spec, out_dir=out_dir, config=config, clock=clock, log_fn=log_fn)
        self.system = system = system or RaySystemConfig()
        self.eval_opponents = eval_teams = load_eval_opponents(
            spec.run.eval_opponents, spec.simulator
        )
        self._owns_ray = connect(system)
        self._closed = False
        self._node_lost = False  # this node's raylet died under a stopping run
        num_workers = spec.rollout.num_workers
        plan = plan_resources(
            system,
            num_workers=num_workers,
            cluster_resources=ray.cluster_resources(),
            node_cpus=alive_node_cpus(),
            driver_node=ray.get_runtime_context().get_node_id(),
        )
        self.worker_cpus = plan.worker_cpus
        self._reservation: PlacementGroup | None = None
        self._services: list[ActorHandle] = []  # the league and learner actors once started
        self.pool: WorkerPool | None = None
        self._pending_eval: list[PendingEvaluation] = []
        self._eval_opponents: list[tuple[str, str | ray.ObjectRef]] = []
        self._last_end: float | None = None  # when the previous iteration ended
        self.learner_seconds = 0.0  # summed `UpdateResult.seconds`
        try:  # anything that fails on the way leaves no actor, reservation or cluster behind
            self._reservation = group = reserve(
                plan.bundles,
                timeout_s=system.reserve_timeout_s,
                label_selectors=plan.label_selectors,
            )
            # bots by name, checkpoint teams put once into the object store for every evaluation
            self._eval_opponents = [
                (team.label, team.who if isinstance(team.who, str) else ray.put(team.who))
                for team in eval_teams
            ]
            scheme = make_scheme(
                spec.opponent, seed=spec.seed, snapshot_dir=self.checkpoints.snapshot_dir
            )
            self.league = start_league(scheme)
            self._services.append(self.league)
            self.learner_actor = start_learner(
                num_cpus=plan.learner_cpus,
                num_gpus=plan.learner_gpus,
                scheduling=in_bundle(group, LEARNER_BUNDLE),
                spec=spec,
                device=device or ("cuda" if plan.learner_gpus else "cpu"),
                num_threads=max(1, int(plan.learner_cpus)),
                init=init,
            )
            self._services.append(self.learner_actor)
            self._published: Published = ray.get(self.learner_actor.publish.remote())
            # the league must know the initial policy before any worker samples from it
            ray.get(self.league.on_learner_update.remote(self._published.weights, 0))
            self.pool = WorkerPool(
                size=num_workers,
                capacity=system.fragments_per_update(num_workers),
                spawn=self._spawn,
                published=lambda: self._published,
                timeout_s=system.worker_timeout_s,
            )
        except BaseException:
            self.close()
            raise

    # -- the learner, as far as the driver knows it ------------------------------------------

    @property
    def learner(self) -> LearnerView:
        """`version`, `shaping`, `weights()`, `state_dict()`, as `LocalRunner.learner` has them."""
        return LearnerView(self.learner_actor, lambda: self._published)

    @property
    def version(self) -> int:
        """The learner's version (updates done), as last published."""
        return self._published.version

    @property
    def workers(self) -> list[ActorHandle]:
        """The rollout worker actors, by slot."""
        return self.pool.workers if self.pool is not None else []

    def _spawn(self, slot: int, index: int, avoid: frozenset[str]) -> ActorHandle:
        """Worker actor `index` in the reservation's bundle of `slot`, or beside it when that
        bundle went with a node and the nodes left have no room for it (`worker_placement`)."""
        assert self._reservation is not None, "the runner reserved its resources at start"
        workers_on = Counter(n for n in (self.pool.nodes if self.pool else []) if n is not None)
        place = worker_placement(
            self._reservation,
            worker_bundle(slot),
            cpus=self.worker_cpus,
            avoid=avoid,
            workers_on=workers_on,
        )
        if place.num_cpus == 0.0:
            log.warning(
                "rollout worker %d starts beside the reservation on node %s, sharing its "
                "cores: its bundle is on a node that is going or gone, and Ray has not placed "
                "it on another",
                slot,
                place.node,
            )
        return start_rollout_worker(
            num_cpus=place.num_cpus,
            scheduling=place.scheduling,
            league=self.league,
            spec=self.spec,
            index=index,
        )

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
        self._published = result.published
        self.learner_seconds += result.seconds
        self.league.on_learner_update.remote(result.published.weights, self.version)
        league_metrics = self.league.metrics.remote()  # runs after on_learner_update
        metrics = dict(result.metrics)
        metrics.update(merge_worker_metrics([f.info.metrics for f in batch]))
        metrics.update(ray.get(league_metrics))
        lags = [self.version - 1 - f.info.policy_version for f in batch]
        end = time.perf_counter()
        metrics[POLICY_LAG_MAX] = float(max(lags))
        metrics[DROPPED_FRAGMENTS] = float(pool.dropped_fragments)
        metrics[WORKER_RESTARTS] = float(pool.worker_restarts)
        metrics[LOST_FRAGMENTS] = float(pool.lost_fragments)
        metrics[WORKERS_DELIVERING] = float(len(pool.nodes) - pool.nodes.count(None))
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
        if not self.stop_requested():
            return
        here = ray.get_runtime_context().get_node_id()
        answer: list[list[dict]] = []
        # ray.nodes() blocks for good once this node's raylet has died: ask in a daemon
        # thread, which the interpreter does not wait for at exit
        asking = threading.Thread(target=lambda: answer.append(ray.nodes()), daemon=True)
        asking.start()
        asking.join(NODES_TIMEOUT_S)
        alive = bool(answer) and any(n["NodeID"] == here and n["Alive"] for n in answer[0])
        if not alive:
            self._node_lost = True
            raise ProcessesStopped("the signal stopped Ray's own processes too")

    # -- evaluation: tasks beside the training ------------------------------------------------

    def _start_evaluation(self, games: int) -> None:
        refs = [
            submit_evaluation(
                self._published.weights,
                network=self.spec.network,
                opponent=opponent,
                games=games,
                params=self.spec.env,
                seed=self.spec.seed + self.version,
                simulator=self.spec.simulator,
            )
            for _, opponent in self._eval_opponents
        ]
        labels = [label for label, _ in self._eval_opponents]
        self._pending_eval.append(
            PendingEvaluation(
                self.version, self.clock.seconds(), dict(zip(labels, refs, strict=True))
            )
        )

    def _finished_evaluations(self, *, wait: bool) -> list[Evaluation]:
        pending = [ref for evaluation in self._pending_eval for ref in evaluation.refs.values()]
        if not pending:
            return []
        timeout = None if wait else 0
        ready = set(ray.wait(pending, num_returns=len(pending), timeout=timeout)[0])
        finished: list[Evaluation] = []
        for evaluation in list(self._pending_eval):
            if all(ref in ready for ref in evaluation.refs.values()):
                self._pending_eval.remove(evaluation)
                results = dict(
                    zip(evaluation.refs, ray.get(list(evaluation.refs.values())), strict=True)
                )
                finished.append(Evaluation(evaluation.iteration, evaluation.seconds, results))
        return finished

    # -- checkpoints ---------------------------------------------------------------------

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
        self._pool.drop_lost()
        workers = [_saved_state(ref) for ref in self._pool.states]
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
        self._published = ray.get(self.learner_actor.publish.remote())
        pool.restart()
        if CLOCK_KEY in state:  # older checkpoints have none: the clock counts from now on
            self.clock.set(state[CLOCK_KEY])

    # -- shutdown ------------------------------------------------------------------------

    def close(self) -> None:
        """Kill the actors, give their reservation back, and shut Ray down if this runner
        started or joined it (only that, once this node is gone). A second call does
        nothing."""
        if self._closed:
            return
        self._closed = True
        if self._node_lost:  # no call to the cluster would return; shutting an embedded
            if self._owns_ray:  # cluster down reaps its raylet, and its workers then exit
                ray.shutdown()
            return
        if self.pool is not None:
            if self.spec.simulator.on_server:
                # the workers stop their servers first (after the collect each may be in)
                # (bounded: a replacement waiting for a lost node's room never answers)
                workers = self.pool.workers
                ray.wait(
                    [w.close.remote() for w in workers],
                    num_returns=len(workers),
                    timeout=CLOSE_TIMEOUT_S,
                )
            self.pool.close()
        for actor in self._services:
            ray.kill(actor, no_restart=True)
        if self._reservation is not None:
            release(self._reservation)
        self._pending_eval = []
        if self._owns_ray:
            ray.shutdown()

    def __enter__(self) -> RayRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _saved_state(ref: ray.ObjectRef | None) -> Any:
    """A worker's state for a checkpoint; None (new games on resume) when there is none or
    it was lost with its node after `drop_lost` looked."""
    if ref is None:
        return None
    try:
        return ray.get(ref)
    except ObjectLostError:
        return None
