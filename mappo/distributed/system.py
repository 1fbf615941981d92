"""`RayActors`: what one training run holds on a Ray cluster, started together and given back
together: its reservation (one placement group, `reservation`), the league and learner
actors, and the rollout workers' `WorkerPool`.

    actors = RayActors(spec, RaySystemConfig(), snapshot_dir=None)
    actors.pool.gather(learner_version=0, max_policy_lag=4)    # the first fragments
    actors.published = ray.get(actors.learner.update.remote(refs, progress)).published
    actors.close()                                           # and Ray, if it started it

Anything that fails while they start leaves no actor, reservation or cluster behind.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import ray
from ray.actor import ActorHandle
from ray.util.placement_group import PlacementGroup

from league import make_scheme
from mappo.config.spec import ExperimentSpec
from mappo.config.system import RaySystemConfig
from mappo.distributed.actors import Published, start_league, start_learner, start_rollout_worker
from mappo.distributed.pool import WorkerPool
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
from mappo.distributed.session import connect

log = logging.getLogger(__name__)

CLOSE_TIMEOUT_S = 60.0  # how long `close` lets the workers stop their simulators


class RayActors:
    """The league, the learner (`learner`, its newest `published` weights) and the pool of
    `spec.rollout.num_workers` rollout workers, in one reservation of `system`'s resources;
    `snapshot_dir`, `device` and `init` as `LocalRunner`'s."""

    def __init__(
        self,
        spec: ExperimentSpec,
        system: RaySystemConfig,
        *,
        snapshot_dir: Path | None,
        device: str | None = None,
        init: Mapping[str, Any] | None = None,
    ) -> None:
        self.spec = spec
        self.owns_ray = connect(system)
        self.closed = False
        self.node_lost = False  # this node's raylet died (under a stopping run)
        num_workers = spec.rollout.num_workers
        plan = plan_resources(
            system,
            num_workers=num_workers,
            cluster_resources=ray.cluster_resources(),
            node_cpus=alive_node_cpus(),
            driver_node=ray.get_runtime_context().get_node_id(),
        )
        self.worker_cpus = plan.worker_cpus
        self.reservation: PlacementGroup | None = None
        self.services: list[ActorHandle] = []  # the league and learner actors once started
        self.pool: WorkerPool | None = None
        try:
            self.reservation = group = reserve(
                plan.bundles,
                timeout_s=system.reserve_timeout_s,
                label_selectors=plan.label_selectors,
            )
            self.league = start_league(
                make_scheme(spec.opponent, seed=spec.seed, snapshot_dir=snapshot_dir)
            )
            self.services.append(self.league)
            self.learner = start_learner(
                num_cpus=plan.learner_cpus,
                num_gpus=plan.learner_gpus,
                scheduling=in_bundle(group, LEARNER_BUNDLE),
                spec=spec,
                device=device or ("cuda" if plan.learner_gpus else "cpu"),
                num_threads=max(1, int(plan.learner_cpus)),
                init=init,
            )
            self.services.append(self.learner)
            self.published: Published = ray.get(self.learner.publish.remote())
            # the league must know the initial policy before any worker samples from it
            ray.get(self.league.on_learner_update.remote(self.published.weights, 0))
            self.pool = WorkerPool(
                size=num_workers,
                capacity=system.fragments_per_update(num_workers),
                spawn=self._spawn,
                published=lambda: self.published,
                timeout_s=system.worker_timeout_s,
            )
        except BaseException:
            self.close()
            raise

    def _spawn(self, slot: int, index: int, avoid: frozenset[str]) -> ActorHandle:
        """Worker actor `index` in the reservation's bundle of `slot`, or beside it when that
        bundle went with a node and the nodes left have no room for it (`worker_placement`)."""
        assert self.reservation is not None, "the actors reserved their resources first"
        workers_on = Counter(n for n in (self.pool.nodes if self.pool else []) if n is not None)
        place = worker_placement(
            self.reservation,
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

    def close(self) -> None:
        """Kill the actors, give their reservation back, and shut Ray down if this started or
        joined it (only that, once this node is gone). A second call does nothing."""
        if self.closed:
            return
        self.closed = True
        if self.node_lost:  # no call to the cluster would return; shutting an embedded
            if self.owns_ray:  # cluster down reaps its raylet, and its workers then exit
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
        for actor in self.services:
            ray.kill(actor, no_restart=True)
        if self.reservation is not None:
            release(self.reservation)
        if self.owns_ray:
            ray.shutdown()
