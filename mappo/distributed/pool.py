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

Node loss. The objects a worker made live on its node, so when a node goes, the fragments
and worker states kept there are forgotten (`drop_lost`), and its workers' replacements start
on the nodes left (`spawn` is told which nodes to keep off: those whose workers stopped
answering, which Ray reports dead only some seconds later); the other workers go on
meanwhile. A pool whose workers all stay silent for
`timeout_s` raises `WorkersLost`, after saying every `WAIT_LOG_SECONDS` what it waits for.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import ray
from ray.actor import ActorHandle
from ray.exceptions import ActorUnavailableError, ObjectLostError, RayActorError

from mappo.distributed.actors import FragmentInfo, Published
from mappo.distributed.config import select_batch
from mappo.logs.metrics import (
    DROPPED_FRAGMENTS,
    LOST_FRAGMENTS,
    WORKER_RESTARTS,
    WORKERS_DELIVERING,
)

log = logging.getLogger(__name__)

WAIT_LOG_SECONDS = 60.0  # how often a pool that waits for fragments says so
CHECK_SECONDS = 2.0  # how often a wait for the learner calls its `check`
# how long a node whose worker stopped answering is kept off (Ray marks a lost node dead
# well within it; a node that answers again is used again after it)
SUSPECT_SECONDS = 120.0

Spawn = Callable[[int, int, frozenset[str]], ActorHandle]  # (slot, index, nodes to keep off)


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


class WorkersLost(RuntimeError):
    """No rollout worker delivered a fragment within the pool's timeout."""


class WorkerPool:
    """Worker actors in `size` slots, their collect calls and the fragments that arrived.

    `spawn(slot, index, avoid)` starts the worker of `slot` on a node outside `avoid`;
    `index` counts the actors started (its seed: a replaced worker plays new games).
    `published()` is the driver's newest `Published` weights, sent with every collect call.
    `timeout_s` bounds how long the pool waits for any fragment (None: for ever).
    """

    def __init__(
        self,
        *,
        size: int,
        capacity: int,
        spawn: Spawn,
        published: Callable[[], Published],
        timeout_s: float | None = None,
    ) -> None:
        self.capacity = capacity
        self.timeout_s = timeout_s
        self._spawn = spawn
        self._published = published
        self._spawned = 0
        self.workers: list[ActorHandle] = []
        self.inflight: dict[ray.ObjectRef, InFlight] = {}
        # per slot, the state after the worker's newest fragment that arrived (None: none yet)
        self.states: list[ray.ObjectRef | None] = [None] * size
        # per slot, the node of its worker's newest fragment (None: its worker, new or on a
        # lost node, has delivered none)
        self.nodes: list[str | None] = [None] * size
        self.buffer: list[Fragment] = []  # arrived, not yet used, of this generation
        self.idle: list[int] = []  # slots that wait for room in the buffer
        self.generation = 0
        self.collected_agent_steps = 0  # by all fragments that arrived, used or not
        self.arrived_fragments = 0
        self.dropped_fragments = 0
        self.worker_restarts = 0
        self.lost_fragments = 0  # arrived, then lost with their node before the learner read them
        self._suspects: dict[str, float] = {}  # node -> when a worker there stopped answering
        for slot in range(size):
            self.workers.append(self._start(slot))
        for slot in range(size):
            self._submit(slot)

    def _start(self, slot: int) -> ActorHandle:
        index, self._spawned = self._spawned, self._spawned + 1
        now = time.monotonic()
        avoid = frozenset(n for n, t in self._suspects.items() if now - t < SUSPECT_SECONDS)
        return self._spawn(slot, index, avoid)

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
        self.nodes[flight.slot] = info.node_id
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
        lines = str(error).strip().splitlines()  # Ray's errors run over several lines
        cause = lines[0] if lines else type(error).__name__
        log.warning("rollout worker in slot %d died (%s); starting a new one", slot, cause)
        node = self.nodes[slot]
        if node is not None and isinstance(error, ActorUnavailableError):
            # it stopped answering while Ray still counts it alive: its node may be going
            self._suspects[node] = time.monotonic()
        ray.kill(self.workers[slot], no_restart=True)
        self.workers[slot] = self._start(slot)
        self.states[slot], self.nodes[slot] = None, None  # the new worker's games are new
        self.worker_restarts += 1
        self.drop_lost()  # a dead worker may mean a lost node
        self._submit(slot)

    def drop_lost(self) -> int:
        """Forget the waiting fragments and worker states kept on nodes that are gone (their
        objects went with them); returns how many fragments were dropped."""
        alive = {node["NodeID"] for node in ray.nodes() if node["Alive"]}
        kept = [f for f in self.buffer if f.info.node_id in alive]
        lost = len(self.buffer) - len(kept)
        self.buffer = kept
        for slot, node in enumerate(self.nodes):
            if node is not None and node not in alive:
                self.states[slot], self.nodes[slot] = None, None
        if lost:
            log.warning("%d fragments were lost with their node; collecting others", lost)
            self.lost_fragments += lost
            self._refill()
        return lost

    def lose(self, batch: list[Fragment]) -> None:
        """Count a batch whose update failed because some of its fragments were lost with
        their node (all of it is dropped: a node that is going may not be marked dead yet),
        and forget what lost nodes held."""
        self.lost_fragments += len(batch)
        self.drop_lost()

    def wait(
        self, until: ray.ObjectRef | None = None, *, check: Callable[[], None] | None = None
    ) -> bool:
        """Receive the next finished collect call(s); True once `until` is ready instead.

        Waiting for fragments alone (no `until`) is bounded by `timeout_s` (`WorkersLost`);
        while waiting for `until`, `check()` is called every `CHECK_SECONDS` (it may raise
        to stop waiting)."""
        refs = list(self.inflight) if until is None else [until, *self.inflight]
        waited = 0.0
        while True:
            timeout = WAIT_LOG_SECONDS if until is None or check is None else CHECK_SECONDS
            ready, _ = ray.wait(refs, num_returns=1, timeout=timeout)
            if ready:
                break
            if until is not None:
                if check is not None:
                    check()
                continue  # the learner is busy, and the workers' time is not up to them
            waited += WAIT_LOG_SECONDS
            silent = self.nodes.count(None)
            if self.collected_agent_steps == 0 and (
                self.timeout_s is None or waited < self.timeout_s
            ):  # the first fragments of slow workers on a small machine
                log.info("waiting for the workers' first fragments (%.0f s)", waited)
                continue
            log.warning(
                "no fragment arrived for %.0f s; %d of %d workers have delivered none since "
                "they started (still on their first fragment, or their bundles wait for a "
                "node with room, e.g. after a node was lost)",
                waited,
                silent,
                len(self.workers),
            )
            if self.timeout_s is not None and waited >= self.timeout_s:
                raise WorkersLost(
                    f"no rollout worker delivered a fragment for {waited:.0f} s "
                    f"(system.worker_timeout_s={self.timeout_s:g}); the cluster lost the "
                    "nodes they ran on, or has no room left for them: resume= the run's last "
                    "checkpoint on a cluster with room"
                )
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

    def metrics(self) -> dict[str, float]:
        """The pool's counters so far, and how many workers deliver now."""
        return {
            DROPPED_FRAGMENTS: float(self.dropped_fragments),
            WORKER_RESTARTS: float(self.worker_restarts),
            LOST_FRAGMENTS: float(self.lost_fragments),
            WORKERS_DELIVERING: float(len(self.nodes) - self.nodes.count(None)),
        }

    def saved_states(self) -> list[Any]:
        """Per slot, the worker's state after its newest fragment that arrived, for a
        checkpoint; None (new games on resume) for a worker with none yet, a replaced one,
        or one whose state went with its node."""
        self.drop_lost()
        saved: list[Any] = []
        for ref in self.states:
            try:
                saved.append(None if ref is None else ray.get(ref))
            except ObjectLostError:  # lost after `drop_lost` looked
                saved.append(None)
        return saved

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
