"""`RayRunner`: the training loop of `LocalRunner` over Ray actors, with the same surface.

    runner = RayRunner(env_params=EnvParams.for_team_size(11), system=RaySystemConfig())
    history = runner.run(iterations=1000)    # gather fragments -> update -> evaluate -> save
    runner.close()                           # kills the actors (and an embedded cluster)

The driver keeps one `collect` call in flight per worker and resubmits it the moment it
returns, so workers never wait for the learner or for each other. It reads only each call's
small `FragmentInfo`; the trajectories stay in the object store until the learner resolves
their references. See the package docstring for the whole data flow.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import ray
from ray.actor import ActorHandle
from ray.exceptions import RayActorError
from ray.util.placement_group import PlacementGroup

from football_env.params import EnvParams
from league import SchemeConfig, SelfPlayConfig, make_scheme
from mappo import metrics as M
from mappo.config import NetworkConfig, PPOConfig
from mappo.curriculum import CurriculumConfig
from mappo.distributed.actors import (
    FragmentInfo,
    Published,
    UpdateResult,
    start_league,
    start_learner,
    start_rollout_worker,
    submit_evaluation,
)
from mappo.distributed.config import RaySystemConfig, select_batch
from mappo.distributed.reservation import in_bundle, plan_resources, release, reserve
from mappo.distributed.session import LearnerView, connect
from mappo.metrics import DROPPED_FRAGMENTS, POLICY_LAG_MAX, WORKER_RESTARTS
from mappo.runner import (
    WORKERS_KEY,
    Checkpoints,
    Deadline,
    LogFn,
    RunConfig,
    load_worker_states,
    merge_worker_metrics,
)
from mappo.simulator import SimulatorConfig

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class _InFlight:
    """A collect call the driver waits for (keyed by its `FragmentInfo` reference)."""

    slot: int  # the worker's place in `RayRunner.workers`
    trajectories: ray.ObjectRef  # -> list[Trajectory], never fetched by the driver
    worker_state: ray.ObjectRef  # -> the worker's state after this fragment (checkpoints)
    generation: int  # the runner's generation when submitted (resume starts a new one)


@dataclass(frozen=True)
class _Fragment:
    info: FragmentInfo
    trajectories: ray.ObjectRef


class RayRunner(Checkpoints):
    """Rollout worker actors, one learner actor and one league actor, driven from here.

    Arguments as `LocalRunner`'s, plus `system`; the number of workers is
    `system.num_workers` (`run.num_workers` is not used).
    """

    def __init__(
        self,
        *,
        env_params: EnvParams,
        network: NetworkConfig | None = None,
        ppo: PPOConfig | None = None,
        curriculum: CurriculumConfig | None = None,
        opponent: SchemeConfig | None = None,
        run: RunConfig | None = None,
        system: RaySystemConfig | None = None,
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
        self.run_config = run or RunConfig()
        self.system = system = system or RaySystemConfig()
        self.network = network or NetworkConfig()
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.seed = seed
        self.log_fn = log_fn
        self.config: dict[str, Any] | None = None  # the resolved run config, saved in checkpoints
        self._owns_ray = connect(system)
        self._closed = False
        plan = plan_resources(system, cluster_resources=ray.cluster_resources())
        self.worker_cpus = plan.worker_cpus
        self._reservation: PlacementGroup | None = None
        self._services: list[ActorHandle] = []  # the league and learner actors once started
        self.workers: list[ActorHandle] = []
        self._spawned = 0  # worker actors started so far; each one's seed offset
        self._inflight: dict[ray.ObjectRef, _InFlight] = {}
        # per slot, the state after the worker's newest fragment that arrived (None: none yet)
        self._worker_states: list[ray.ObjectRef | None] = [None] * system.num_workers
        self._buffer: list[_Fragment] = []  # arrived, not yet used, of this generation
        self._idle: list[int] = []  # slots that wait for room in the buffer (backpressure)
        self._generation = 0
        self._pending_eval: list[ray.ObjectRef] = []
        self._clock: float | None = None  # when the previous iteration ended
        self.collected_agent_steps = 0  # by all fragments that arrived, used or not
        self.arrived_fragments = 0
        self.dropped_fragments = 0
        self.worker_restarts = 0
        self.learner_seconds = 0.0  # summed `UpdateResult.seconds`
        try:  # anything that fails on the way leaves no actor, reservation or cluster behind
            self._reservation = group = reserve(plan.bundles, timeout_s=system.reserve_timeout_s)
            scheme = make_scheme(
                opponent or SelfPlayConfig(), seed=seed, snapshot_dir=self.snapshot_dir
            )
            self.league = start_league(scheme)
            self._services.append(self.league)
            self.learner_actor = start_learner(
                num_cpus=plan.learner_cpus,
                num_gpus=plan.learner_gpus,
                scheduling=in_bundle(group, plan.learner_bundle),
                network=self.network,
                ppo=ppo,
                curriculum=curriculum,
                device=device or ("cuda" if plan.learner_gpus else "cpu"),
                seed=seed,
                num_threads=max(1, int(plan.learner_cpus)),
                init=init,
            )
            self._services.append(self.learner_actor)
            self._published: Published = ray.get(self.learner_actor.publish.remote())
            # the league must know the initial policy before any worker samples from it
            ray.get(self.league.on_learner_update.remote(self._published.weights, 0))
            self.workers = [self._spawn(slot) for slot in range(system.num_workers)]
            for slot in range(len(self.workers)):
                self._submit(slot)
        except BaseException:
            self.close()
            raise

    # -- the learner, as far as the driver knows it ------------------------------------------

    @property
    def learner(self) -> LearnerView:
        """`version`, `shaping`, `weights()`, `state_dict()`, as `LocalRunner.learner` has them."""
        return LearnerView(self.learner_actor, lambda: self._published)

    @property
    def _group(self) -> PlacementGroup:
        assert self._reservation is not None, "the runner reserved its resources at start"
        return self._reservation

    @property
    def version(self) -> int:
        """The learner's version (updates done), as last published."""
        return self._published.version

    def _version(self) -> int:
        return self.version

    # -- workers -------------------------------------------------------------------------

    def _spawn(self, slot: int) -> ActorHandle:
        """A new worker actor in the reservation's bundle of `slot` (bundle i is worker i's)."""
        index = self._spawned
        self._spawned += 1
        run = self.run_config
        return start_rollout_worker(
            num_cpus=self.worker_cpus,
            scheduling=in_bundle(self._group, slot),
            league=self.league,
            env_params=self.env_params,
            network=self.network,
            num_games=run.games_per_worker,
            fragment_length=run.fragment_length,
            chunk_length=run.chunk_length,
            both_sides=run.both_sides,
            seed=self.seed * 1000 + index,
            worker_index=index,
            simulator=self.simulator,
        )

    def _submit(self, slot: int) -> None:
        trajectories, info, state = self.workers[slot].collect.remote(self._published)
        self._inflight[info] = _InFlight(slot, trajectories, state, self._generation)

    def _receive(self, ref: ray.ObjectRef) -> None:
        """Take in a finished collect call and put its worker back to work."""
        flight = self._inflight.pop(ref)
        try:
            info: FragmentInfo = ray.get(ref)
        except RayActorError as error:
            self._replace(flight.slot, error)
            return
        self.collected_agent_steps += info.agent_steps
        self.arrived_fragments += 1
        if flight.generation == self._generation:
            self._buffer.append(_Fragment(info, flight.trajectories))
            self._worker_states[flight.slot] = flight.worker_state
            if len(self._buffer) > self._capacity:  # the oldest arrival makes room
                self._buffer.pop(0)
                self.dropped_fragments += 1
        if len(self._buffer) >= self._capacity:
            self._idle.append(flight.slot)  # no fragment it collects now could be used
        else:
            self._submit(flight.slot)

    @property
    def _capacity(self) -> int:
        """Fragments the driver holds for the next update: one update's worth.

        Backpressure. A worker whose fragment arrives while the buffer is full waits until
        the learner takes a batch, instead of collecting fragments that would only age out:
        when the learner is the slow part (the paper's 11v11 network on CPU: 228 s per
        update against seconds per fragment) the buffer otherwise grew by every fragment of
        every worker until the lag bound dropped them, gigabytes of trajectories in Ray's
        object store, spilled to disk. Now at most `num_workers` fragments are in flight and
        `fragments_per_update` wait, and the fragments used are fresher.
        """
        return self.system.fragments_per_update

    def _refill(self) -> None:
        """Put the waiting workers back to work once the buffer has room."""
        if len(self._buffer) < self._capacity:
            idle, self._idle = self._idle, []
            for slot in idle:
                self._submit(slot)

    def _replace(self, slot: int, error: Exception) -> None:
        log.warning("rollout worker in slot %d died (%s); starting a new one", slot, error)
        ray.kill(self.workers[slot], no_restart=True)
        self.workers[slot] = self._spawn(slot)
        self._worker_states[slot] = None  # the new worker's games are new
        self.worker_restarts += 1
        self._submit(slot)

    def _wait(self, until: ray.ObjectRef | None = None) -> bool:
        """Receive the next finished collect call(s); True once `until` is ready instead."""
        refs = list(self._inflight) if until is None else [until, *self._inflight]
        ready, _ = ray.wait(refs, num_returns=1)
        if until is not None and ready[0] == until:
            return True
        self._receive(ready[0])
        return False

    def _gather(self) -> list[_Fragment]:
        """The next update's fragments: the freshest that are ready, stale ones dropped."""
        while True:
            chosen, stale = select_batch(
                versions=[f.info.policy_version for f in self._buffer],
                learner_version=self.version,
                batch_fragments=self.system.fragments_per_update,
                max_policy_lag=self.system.max_policy_lag,
            )
            if stale:
                self.dropped_fragments += len(stale)
                log.debug("dropped %d fragments older than the lag bound", len(stale))
            taken = set(chosen) | set(stale)
            batch = [self._buffer[i] for i in chosen]
            self._buffer = [f for i, f in enumerate(self._buffer) if i not in taken]
            self._refill()
            if batch:
                return batch
            self._wait()

    # -- the loop ------------------------------------------------------------------------

    def iterate(self) -> dict[str, float]:
        """gather -> update (workers keep collecting) -> (evaluate) -> (checkpoint)."""
        begin = self._clock if self._clock is not None else time.perf_counter()
        collected_before = self.collected_agent_steps
        batch = self._gather()
        update = self.learner_actor.update.remote([f.trajectories for f in batch])
        while not self._wait(until=update):
            pass
        result: UpdateResult = ray.get(update)
        self._published = result.published
        self.learner_seconds += result.seconds
        self.league.on_learner_update.remote(result.published.weights, self.version)
        league_metrics = self.league.metrics.remote()  # runs after on_learner_update
        metrics = dict(result.metrics)
        metrics.update(merge_worker_metrics([f.info.metrics for f in batch]))
        metrics.update(ray.get(league_metrics))
        lags = [self.version - 1 - f.info.policy_version for f in batch]
        iteration = self.version
        run = self.run_config
        if run.eval_every and iteration % run.eval_every == 0:
            self._pending_eval.extend(self._submit_evaluation())
        metrics.update(self._finished_evaluation(wait=False))
        if run.checkpoint_every and iteration % run.checkpoint_every == 0:
            self.save()
        end = time.perf_counter()
        metrics[POLICY_LAG_MAX] = float(max(lags))
        metrics[DROPPED_FRAGMENTS] = float(self.dropped_fragments)
        metrics[WORKER_RESTARTS] = float(self.worker_restarts)
        metrics[M.AGENT_STEPS_PER_S] = (self.collected_agent_steps - collected_before) / (
            end - begin
        )
        metrics[M.LEARNER_BUSY] = result.seconds / (end - begin)
        self._clock = end
        if self.log_fn is not None:
            self.log_fn(metrics, iteration)
        log.info(
            "iteration %d: %.0f agent-steps/s collected, learner busy %.0f%%, lag %.1f",
            iteration,
            metrics[M.AGENT_STEPS_PER_S],
            100 * metrics[M.LEARNER_BUSY],
            metrics[M.POLICY_LAG],
        )
        return metrics

    def run(self, iterations: int) -> list[dict[str, float]]:
        """Iterate until the learner reaches `iterations` updates (resumed runs continue) or
        `run.max_minutes` have passed since this call, whichever comes first.

        Evaluations still running at the end are waited for; their `eval/*` metrics join the
        last iteration's (and are logged with it once more)."""
        history = []
        deadline = Deadline(self.run_config.max_minutes)
        while self.version < iterations and not deadline.expired():
            history.append(self.iterate())
        final = self._finished_evaluation(wait=True)
        if final and history:
            history[-1].update(final)
            if self.log_fn is not None:
                self.log_fn(final, self.version)
        return history

    # -- evaluation ----------------------------------------------------------------------

    def _submit_evaluation(self, games: int | None = None) -> list[ray.ObjectRef]:
        return [
            submit_evaluation(
                self._published.weights,
                network=self.network,
                opponent=opponent,
                games=games or self.run_config.eval_games,
                params=self.env_params,
                seed=self.seed + self.version,
                simulator=self.simulator,
            )
            for opponent in self.run_config.eval_opponents
        ]

    def _finished_evaluation(self, *, wait: bool) -> dict[str, float]:
        pending = self._pending_eval
        ready, self._pending_eval = ray.wait(
            pending, num_returns=len(pending), timeout=None if wait else 0
        )
        metrics: dict[str, float] = {}
        for part in ray.get(ready):
            metrics.update(part)
        return metrics

    def evaluate(self, games: int | None = None) -> dict[str, float]:
        """`eval/<team>/*` of the published policy against every evaluation opponent (waits)."""
        metrics: dict[str, float] = {}
        for part in ray.get(self._submit_evaluation(games)):
            metrics.update(part)
        return metrics

    # -- checkpoints ---------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """Learner, league and workers, the layout of `LocalRunner.state_dict`.

        A worker's state is the one after its newest fragment that reached the driver (the
        fragment in flight is lost on resume; collection is asynchronous, so a resumed run
        goes on from the same games, not bit-exactly). A worker with no fragment yet, or a
        replaced one, has `None`: it starts new games on resume.
        """
        learner, league = ray.get(
            [self.learner_actor.state_dict.remote(), self.league.state_dict.remote()]
        )
        workers = [None if ref is None else ray.get(ref) for ref in self._worker_states]
        return {"learner": learner, "league": league, WORKERS_KEY: workers}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore the workers' games, learner and league; fragments of the old policy are
        discarded.

        The workers go first: each load runs after the worker's collect in flight, and
        waiting for those collects lets them report their games to the league before the
        league's table is restored over them.
        """
        loads: list[ray.ObjectRef] = []
        load_worker_states(
            self.workers,
            state.get(WORKERS_KEY),
            load=lambda worker, saved: loads.append(worker.load_state.remote(saved)),
        )
        ray.get(loads)
        ray.wait(list(self._inflight), num_returns=len(self._inflight))
        ray.get(
            [
                self.learner_actor.load_state_dict.remote(state["learner"]),
                self.league.load_state_dict.remote(state["league"]),
            ]
        )
        self._published = ray.get(self.learner_actor.publish.remote())
        self._generation += 1
        self._buffer.clear()
        self._refill()
        self._worker_states = [None] * len(self.workers)

    # -- shutdown ------------------------------------------------------------------------

    def close(self) -> None:
        """Kill the actors, give their reservation back, and shut Ray down if this runner
        started or joined it. A second call does nothing."""
        if self._closed:
            return
        self._closed = True
        if self.simulator is not None and self.simulator.name != "football_env":
            # the workers stop their servers first (after the collect each may be in)
            ray.wait([w.close.remote() for w in self.workers], num_returns=len(self.workers))
        for actor in [*self.workers, *self._services]:
            ray.kill(actor, no_restart=True)
        if self._reservation is not None:
            release(self._reservation)
        self.workers = []
        self._inflight.clear()
        self._buffer.clear()
        self._idle = []
        self._pending_eval = []
        if self._owns_ray:
            ray.shutdown()

    def __enter__(self) -> RayRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
