"""`WorkerPool`: the rollout worker actors of a `RayRunner` and their collect calls.

    pool = WorkerPool(size=10, capacity=10, spawn=start_worker, published=lambda: current)
    batch = pool.gather(learner_version=v, max_policy_lag=4)   # the next update's fragments
    while not pool.wait(until=update_ref): pass                # workers go on meanwhile

One collect call is in flight per worker; the pool resubmits it the moment it returns, with
the weights `published()` names then. It reads only each call's small `FragmentInfo`: the
trajectories stay in the object store until the learner resolves their references. At most
`capacity` fragments wait for the learner; a worker whose fragment arrives while they are
that many waits (`idle`) until the learner takes a batch (backpressure). A worker that dies
is replaced in its slot and collects again.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import ray
from ray.actor import ActorHandle
from ray.exceptions import RayActorError

from mappo.distributed.actors import FragmentInfo, Published
from mappo.distributed.config import select_batch

log = logging.getLogger(__name__)

Spawn = Callable[[int, int], ActorHandle]  # (slot, index) -> a new worker actor


@dataclass(frozen=True)
class InFlight:
    """A collect call the pool waits for (keyed by its `FragmentInfo` reference)."""

    slot: int  # the worker's place in `WorkerPool.workers`
    trajectories: ray.ObjectRef  # -> list[Trajectory], never fetched by the driver
    worker_state: ray.ObjectRef  # -> the worker's state after this fragment (checkpoints)
    generation: int  # the pool's generation when submitted (a resume starts a new one)


@dataclass(frozen=True)
class Fragment:
    """A fragment that arrived: what the driver knows of it and where its data is."""

    info: FragmentInfo
    trajectories: ray.ObjectRef


class WorkerPool:
    """Worker actors in `size` slots, their collect calls and the fragments that arrived.

    `spawn(slot, index)` starts the worker of `slot`; `index` counts the actors started
    (its seed: a replaced worker plays new games). `published()` is the driver's newest
    `Published` weights, sent with every collect call.
    """

    def __init__(
        self, *, size: int, capacity: int, spawn: Spawn, published: Callable[[], Published]
    ) -> None:
        self.capacity = capacity
        self._spawn = spawn
        self._published = published
        self._spawned = 0
        self.workers: list[ActorHandle] = []
        self.inflight: dict[ray.ObjectRef, InFlight] = {}
        # per slot, the state after the worker's newest fragment that arrived (None: none yet)
        self.states: list[ray.ObjectRef | None] = [None] * size
        self.buffer: list[Fragment] = []  # arrived, not yet used, of this generation
        self.idle: list[int] = []  # slots that wait for room in the buffer
        self.generation = 0
        self.collected_agent_steps = 0  # by all fragments that arrived, used or not
        self.arrived_fragments = 0
        self.dropped_fragments = 0
        self.worker_restarts = 0
        for slot in range(size):
            self.workers.append(self._start(slot))
        for slot in range(size):
            self._submit(slot)

    def _start(self, slot: int) -> ActorHandle:
        index, self._spawned = self._spawned, self._spawned + 1
        return self._spawn(slot, index)

    def _submit(self, slot: int) -> None:
        trajectories, info, state = self.workers[slot].collect.remote(self._published())
        self.inflight[info] = InFlight(slot, trajectories, state, self.generation)

    def _receive(self, ref: ray.ObjectRef) -> None:
        """Take in a finished collect call and put its worker back to work."""
        flight = self.inflight.pop(ref)
        try:
            info: FragmentInfo = ray.get(ref)
        except RayActorError as error:
            self._replace(flight.slot, error)
            return
        self.collected_agent_steps += info.agent_steps
        self.arrived_fragments += 1
        if flight.generation == self.generation:
            self.buffer.append(Fragment(info, flight.trajectories))
            self.states[flight.slot] = flight.worker_state
            if len(self.buffer) > self.capacity:  # the oldest arrival makes room
                self.buffer.pop(0)
                self.dropped_fragments += 1
        if len(self.buffer) >= self.capacity:
            self.idle.append(flight.slot)  # no fragment it collects now could be used
        else:
            self._submit(flight.slot)

    def _refill(self) -> None:
        """Put the waiting workers back to work once the buffer has room."""
        if len(self.buffer) < self.capacity:
            idle, self.idle = self.idle, []
            for slot in idle:
                self._submit(slot)

    def _replace(self, slot: int, error: Exception) -> None:
        log.warning("rollout worker in slot %d died (%s); starting a new one", slot, error)
        ray.kill(self.workers[slot], no_restart=True)
        self.workers[slot] = self._start(slot)
        self.states[slot] = None  # the new worker's games are new
        self.worker_restarts += 1
        self._submit(slot)

    def wait(self, until: ray.ObjectRef | None = None) -> bool:
        """Receive the next finished collect call(s); True once `until` is ready instead."""
        refs = list(self.inflight) if until is None else [until, *self.inflight]
        ready, _ = ray.wait(refs, num_returns=1)
        if until is not None and ready[0] == until:
            return True
        self._receive(ready[0])
        return False

    def gather(self, *, learner_version: int, max_policy_lag: int) -> list[Fragment]:
        """The next update's fragments (`capacity` at most): the freshest that are ready,
        those more than `max_policy_lag` versions behind dropped."""
        while True:
            chosen, stale = select_batch(
                versions=[f.info.policy_version for f in self.buffer],
                learner_version=learner_version,
                batch_fragments=self.capacity,
                max_policy_lag=max_policy_lag,
            )
            if stale:
                self.dropped_fragments += len(stale)
                log.debug("dropped %d fragments older than the lag bound", len(stale))
            taken = set(chosen) | set(stale)
            batch = [self.buffer[i] for i in chosen]
            self.buffer = [f for i, f in enumerate(self.buffer) if i not in taken]
            self._refill()
            if batch:
                return batch
            self.wait()

    def restart(self) -> None:
        """A new generation after a resume: the calls in flight have finished (the caller
        waited), the fragments of the old policy are discarded, the workers collect again."""
        self.generation += 1
        self.buffer.clear()
        self._refill()
        self.states = [None] * len(self.workers)

    def close(self) -> None:
        """Kill the worker actors."""
        for actor in self.workers:
            ray.kill(actor, no_restart=True)
        self.workers = []
        self.inflight.clear()
        self.buffer.clear()
        self.idle = []
