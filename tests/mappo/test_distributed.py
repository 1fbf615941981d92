"""The Ray system: resource decisions, batch selection, and real actors end to end.

Ray tests share the session cluster of `tests/conftest.py` (4 logical CPUs). The multi-node
tests need a cluster of their own: they run this file as a script in a subprocess
(`--multinode`, `--node-loss`).
Sizes are tiny (2v2, 4 games per worker, 50-step fragments) so that the file stays fast.
"""

from __future__ import annotations

import gc
import json
import logging
import sys
import time
from dataclasses import asdict, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import ray
import torch

from football_env.params import EnvParams
from league import LeagueConfig
from league.core import METRIC_GAMES_TOTAL, METRIC_SIZE
from mappo.algorithm.learner import Learner
from mappo.algorithm.rollout import RolloutWorker
from mappo.algorithm.trajectory import Trajectory
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.distributed import (
    DROPPED_FRAGMENTS,
    POLICY_LAG_MAX,
    WORKER_RESTARTS,
    RayRunner,
    RaySystemConfig,
    connect,
    learner_num_gpus,
    select_batch,
    split_cpus,
)
from mappo.distributed import pool as pool_module
from mappo.distributed.actors import UpdateResult
from mappo.distributed.pool import WorkerPool, WorkersLost
from mappo.distributed.session import StoreUsage, object_store_usage
from mappo.evaluation.games import evaluate
from mappo.logs import metrics as M
from mappo.loop.checkpoint import (
    latest_checkpoint,
    load_checkpoint,
    load_policy,
    save_checkpoint,
    with_config,
)
from mappo.loop.local import WORKERS_KEY, LocalRunner
from mappo.loop.schedule import Hooks
from mappo.networks.policy import Policy

TINY = NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16)
# 50-step episodes: every 50-step fragment finishes its 4 games, so the league gets results
PARAMS = EnvParams.for_team_size(2).replace(episode_length=50)
ROLLOUT = RolloutConfig(num_workers=2, games_per_worker=4, fragment_length=50, chunk_length=25)
RUN = RunConfig(eval_every=0, checkpoint_every=2)
FRAGMENT_STEPS = 50 * 4 * 2  # T x (B games x N_team learning players)
OPPONENT = LeagueConfig(snapshot_every=1, include_latest=True, min_games=0)


def make_spec(
    num_workers: int = 2,
    *,
    rollout: RolloutConfig = ROLLOUT,
    run: RunConfig = RUN,
    ppo: PPOConfig | None = None,
) -> ExperimentSpec:
    """2v2 league games of `ROLLOUT`'s shape with `num_workers` workers, seed 3."""
    return ExperimentSpec(
        env=PARAMS,
        network=TINY,
        ppo=ppo or PPOConfig(),
        opponent=OPPONENT,
        rollout=replace(rollout, num_workers=num_workers),
        run=run,
        seed=3,
    )


def make_runner(
    system: RaySystemConfig, num_workers: int = 2, *, spec: Any = None, **kwargs: Any
) -> RayRunner:
    return RayRunner(spec or make_spec(num_workers), system, **kwargs)


# -- pure decisions --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"num_cpus": 0}, "num_cpus must be an integer >= 1"),
        ({"address": "auto", "num_cpus": 4}, "num_cpus sizes the embedded cluster"),
        ({"address": ""}, "address must be None"),
        ({"batch_fragments": 0}, "batch_fragments must be an integer >= 1"),
        ({"max_policy_lag": -1}, "max_policy_lag must be an integer >= 0"),
        ({"learner_gpu": "yes"}, "learner_gpu must be one of"),
        ({"reserve_timeout_s": 0}, "reserve_timeout_s must be a number > 0 or null"),
        ({"worker_timeout_s": -5}, "worker_timeout_s must be a number > 0 or null"),
    ],
)
def test_config_rejects_bad_values(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        RaySystemConfig(**kwargs)


def test_batch_fragments_default_to_one_per_worker() -> None:
    assert RaySystemConfig().fragments_per_update(6) == 6
    assert RaySystemConfig(batch_fragments=2).fragments_per_update(6) == 2


def test_learner_asks_for_a_gpu_only_when_the_cluster_has_one() -> None:
    cpu_only = {"CPU": 16.0, "memory": 1e9}
    one_gpu = {"CPU": 16.0, "GPU": 1.0}
    half_gpu = {"CPU": 16.0, "GPU": 0.5}  # a fraction left of a shared GPU: not a whole one
    assert learner_num_gpus(mode="auto", cluster_resources=cpu_only) == 0
    assert learner_num_gpus(mode="auto", cluster_resources=half_gpu) == 0
    assert learner_num_gpus(mode="auto", cluster_resources=one_gpu) == 1
    assert learner_num_gpus(mode="always", cluster_resources=one_gpu) == 1
    assert learner_num_gpus(mode="never", cluster_resources=one_gpu) == 0
    assert learner_num_gpus(mode="never", cluster_resources=cpu_only) == 0
    with pytest.raises(RuntimeError, match="has no GPU"):
        learner_num_gpus(mode="always", cluster_resources=cpu_only)
    with pytest.raises(ValueError, match="learner_gpu must be one of"):
        learner_num_gpus(mode="cuda", cluster_resources=one_gpu)


def test_split_cpus_worked_examples() -> None:
    # enough CPUs: one each
    assert split_cpus(total=16, num_workers=10) == (1.0, 1.0)
    assert split_cpus(total=11, num_workers=10) == (1.0, 1.0)
    # the test cluster: the learner keeps 1, 10 workers share 3 -> 0.3 each
    assert split_cpus(total=4, num_workers=10) == (1.0, pytest.approx(0.3))
    # this 2-core machine: 1 left for 10 workers -> 0.1 each
    assert split_cpus(total=2, num_workers=10) == (1.0, pytest.approx(0.1))
    # 3 CPUs, 3 workers: 2 / 3 = 0.66666.. rounded down to Ray's 1e-4 step
    assert split_cpus(total=3, num_workers=3) == (1.0, pytest.approx(0.6666))
    # one CPU: the learner takes half, 2 workers a quarter each
    assert split_cpus(total=1, num_workers=2) == (0.5, pytest.approx(0.25))
    learner, worker = split_cpus(total=3, num_workers=7)
    assert learner + 7 * worker <= 3  # never more than the cluster has
    with pytest.raises(RuntimeError, match="no CPUs"):
        split_cpus(total=0, num_workers=2)


def test_select_batch_worked_example() -> None:
    # learner at version 5, lag bound 2: versions 5, 4, 3 are usable; 2 (lag 3) and 6 (a
    # version the learner does not have) are stale.
    versions = [3, 5, 2, 4, 5, 6]
    chosen, stale = select_batch(
        versions=versions, learner_version=5, batch_fragments=3, max_policy_lag=2
    )
    assert stale == [2, 5]
    assert chosen == [1, 4, 3]  # the two version-5 fragments in arrival order, then version 4
    # too few usable fragments: none chosen yet, the stale ones still reported
    chosen, stale = select_batch(
        versions=versions, learner_version=5, batch_fragments=5, max_policy_lag=2
    )
    assert (chosen, stale) == ([], [2, 5])
    # lag bound 0: only fragments of the learner's own version
    chosen, stale = select_batch(
        versions=versions, learner_version=5, batch_fragments=2, max_policy_lag=0
    )
    assert (chosen, stale) == ([1, 4], [0, 2, 3, 5])


# -- real actors -----------------------------------------------------------------------------


class GetSpy:
    """Wraps `ray.get` on the driver and keeps everything it returned."""

    def __init__(self, real: Any) -> None:
        self.real = real
        self.values: list[Any] = []

    def __call__(self, refs: Any, *args: Any, **kwargs: Any) -> Any:
        out = self.real(refs, *args, **kwargs)
        self.values.append(out)
        return out


def holds_experience(value: Any) -> bool:
    """Whether `value` is, or contains, a trajectory or a numpy array."""
    if isinstance(value, Trajectory | np.ndarray):
        return True
    if isinstance(value, dict):
        return any(holds_experience(v) for v in value.values())
    if isinstance(value, list | tuple):
        return any(holds_experience(v) for v in value)
    if is_dataclass(value) and not isinstance(value, type):
        return any(holds_experience(getattr(value, f.name)) for f in fields(value))
    return False


@pytest.fixture(scope="module")
def trained(ray_cluster, tmp_path_factory):
    """Two workers, three updates, checkpoints every two, a linear learning-rate schedule,
    with `ray.get` spied on."""
    out_dir = tmp_path_factory.mktemp("ray_run")
    spy = GetSpy(ray.get)
    batch: list[Any] = []  # the driver-side handles of the trajectories of every update
    gather = WorkerPool.gather

    def recording_gather(self: WorkerPool, **kwargs: int) -> list[Any]:
        fragments = gather(self, **kwargs)
        batch.extend(f.trajectories for f in fragments)
        return fragments

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ray, "get", spy)
        patch.setattr(WorkerPool, "gather", recording_gather)
        spec = make_spec(ppo=PPOConfig(lr=6e-4, lr_schedule="linear"))
        runner = make_runner(RaySystemConfig(), spec=spec, out_dir=out_dir)
        try:
            history = runner.run(iterations=3)
            nodes = [spy.real(w.node.remote()) for w in runner.workers]
            league_state = runner.state_dict()["league"]
        finally:
            runner.close()
    return {
        "history": history,
        "spy": spy,
        "batch": batch,
        "nodes": nodes,
        "out_dir": out_dir,
        "league_state": league_state,
    }


def test_connect_uses_the_running_instance(ray_cluster) -> None:
    assert ray.is_initialized()
    assert connect(RaySystemConfig(address="auto")) is False  # joins nothing, starts nothing


def test_run_end_to_end(trained) -> None:
    history = trained["history"]
    assert [m[M.ITERATION] for m in history] == [1.0, 2.0, 3.0]
    # the driver gives the learner actor the run's progress: 0, 1/3, 2/3 of the updates
    assert [m[M.LEARNING_RATE] for m in history] == pytest.approx([6e-4, 4e-4, 2e-4])
    assert history[-1][M.AGENT_STEPS] == 3 * 2 * FRAGMENT_STEPS  # 2 fragments per update
    for metrics in history:
        assert 0 <= metrics[M.POLICY_LAG] <= metrics[POLICY_LAG_MAX] <= 4
        assert 0 < metrics[M.LEARNER_BUSY] <= 1
        assert metrics[M.AGENT_STEPS_PER_S] >= 0
        assert np.isfinite(metrics[M.POLICY_LOSS])
        assert metrics[WORKER_RESTARTS] == 0
        assert DROPPED_FRAGMENTS in metrics
    # the league got every finished game (4 per fragment, plus the fragments in flight) and
    # a snapshot per update besides the latest policy
    assert history[-1][METRIC_GAMES_TOTAL] >= 3 * 2 * 4
    assert history[-1][METRIC_SIZE] == 1 + 4  # latest + snapshots of versions 0..3
    assert len(set(trained["nodes"])) == 1  # one node in the session cluster
    assert ray.is_initialized()  # the runner left the session's Ray running


def test_updates_report_fragment_bytes_and_the_object_store(trained) -> None:
    history = trained["history"]
    first = [trained["spy"].real(ref) for ref in trained["batch"][:2]]  # update 1's batch
    trajectories = [t for fragment in first for t in fragment]
    per_step = sum(t.nbytes for t in trajectories) / sum(t.agent_steps for t in trajectories)
    assert history[0][M.FRAGMENT_BYTES_PER_STEP] == pytest.approx(per_step)
    for metrics in history:
        assert metrics[M.OBJECT_STORE_MIB] > 0  # the published weights at least
        assert metrics[M.OBJECT_STORE_OBJECTS] >= 1
        assert metrics[M.OBJECT_STORE_SPILLED_MIB] >= 0


def settled_store_usage(timeout_s: float = 20.0) -> StoreUsage:
    """The store's usage once objects that earlier tests left are freed (Ray frees them
    asynchronously): two readings half a second apart that agree."""
    gc.collect()
    deadline = time.monotonic() + timeout_s
    usage = object_store_usage()
    while True:
        assert usage is not None
        time.sleep(0.5)
        again = object_store_usage()
        assert again is not None
        if again.used_bytes == usage.used_bytes or time.monotonic() > deadline:
            return again
        usage = again


def test_object_store_usage_counts_what_is_put(ray_cluster) -> None:
    size = 64 * 1024 * 1024
    before = settled_store_usage()
    assert before.capacity_bytes > 0
    ref = ray.put(np.zeros(size, np.uint8))
    after = object_store_usage()
    assert after is not None
    # this object, whatever else the shared cluster frees meanwhile (earlier tests leave
    # objects of a few MiB at most; the store is settled first)
    assert size <= after.used_bytes - before.used_bytes + 8 * 1024 * 1024
    assert after.used_bytes - before.used_bytes <= size + 8 * 1024 * 1024
    del ref


def test_object_store_usage_is_unknown_when_ray_cannot_say(ray_cluster, monkeypatch, caplog):
    from ray._private import internal_api

    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise ConnectionError("raylet gone")

    monkeypatch.setattr(internal_api, "get_memory_info_reply", refuse)
    with caplog.at_level(logging.WARNING):
        assert object_store_usage() is None
        assert object_store_usage() is None
    warnings = [r.getMessage() for r in caplog.records if "object store" in r.getMessage()]
    assert warnings == ["cannot read Ray's object store usage: ConnectionError: raylet gone"]


def test_trajectories_reach_the_learner_by_reference(trained) -> None:
    assert len(trained["batch"]) == 3 * 2
    assert all(isinstance(ref, ray.ObjectRef) for ref in trained["batch"])
    returned = trained["spy"].values
    assert not any(holds_experience(value) for value in returned)
    updates = [v for v in returned if isinstance(v, UpdateResult)]
    assert len(updates) == 3
    assert all(u.fragments == 2 and u.trajectories == 2 for u in updates)  # resolved there


def test_resume_continues_version_and_league(trained, tmp_path) -> None:
    checkpoints = Path(trained["out_dir"]) / "checkpoints"
    assert latest_checkpoint(checkpoints) is not None
    assert latest_checkpoint(checkpoints).name == "checkpoint_00000002.pt"
    saved_workers = load_checkpoint(checkpoints)[WORKERS_KEY]
    assert len(saved_workers) == 2
    # each worker's games after its newest fragment that reached the driver; collection is
    # asynchronous, so on a busy machine one worker may have delivered all of them (its
    # slot's state is then None: that worker starts new games on resume)
    delivered = [(index, saved) for index, saved in enumerate(saved_workers) if saved is not None]
    assert delivered
    for index, saved in delivered:
        worker = RolloutWorker(make_spec(), index)
        worker.load_state_dict(saved)
        assert worker.env.state.t.tolist() == saved["env"]["state"]["t"].tolist()
    runner = make_runner(RaySystemConfig(), out_dir=tmp_path)
    try:
        runner.resume(checkpoints)
        assert runner.version == runner.learner.version == 2
        resumed = runner.state_dict()
        saved_games = resumed["league"]["games"]
        assert sum(saved_games.values()) > 0
        assert resumed["learner"]["version"] == 2
        history = runner.run(iterations=3)
        assert [m[M.ITERATION] for m in history] == [3.0]
        after = runner.state_dict()["league"]
        assert sum(after["games"].values()) > sum(saved_games.values())
        assert history[-1][METRIC_SIZE] == 1 + 4  # snapshots 0, 1, 2 restored, 3 added
    finally:
        runner.close()
    # the checkpoint layout is LocalRunner's: it loads there too
    local = LocalRunner(make_spec(num_workers=1), device="cpu")
    local.resume(checkpoints)
    assert local.learner.version == 2
    assert local.league.state_dict()["games"] == saved_games


def test_slow_evaluations_are_logged_once_naming_the_update_they_measured(ray_cluster) -> None:
    """Evaluations of 200 full games every 2nd of 6 updates (tiny updates): they finish some
    updates later. Each is logged once, in a later row or its own, naming its update; one
    row per update; the last row holds the final evaluation, of update 6."""
    run = RunConfig(eval_every=2, eval_games=200, eval_opponents=("naive",), checkpoint_every=0)
    logged: list[tuple[dict[str, float], int]] = []
    spec = make_spec(1, run=run)
    with make_runner(
        RaySystemConfig(), 1, spec=spec, hooks=Hooks(row=lambda m, i: logged.append((m, i)))
    ) as runner:
        history = runner.run(iterations=6)
        final = runner.final_evaluation
    assert [m for m, _ in logged] == history
    steps = [i for m, i in logged if M.AGENT_STEPS in m]  # the updates' own rows
    assert steps == [1, 2, 3, 4, 5, 6]
    measured = [(int(m[M.EVAL_ITERATION]), i) for m, i in logged if M.EVAL_ITERATION in m]
    assert sorted(at for at, _ in measured) == [2, 4, 6]  # each evaluation once
    assert all(at <= row for at, row in measured)  # logged at or after the update measured
    assert measured[-1] == (6, 6)  # the final evaluation, waited for at the end
    assert logged[-1][0][M.EVAL_ITERATION] == 6.0
    assert final is not None
    assert final.iteration == 6
    assert final.results["naive"].games == 200
    late = [row - at for at, row in measured[:-1]]
    print("evaluations logged this many updates after the one they measured:", late)


def test_a_checkpoint_team_is_evaluated_on_the_cluster(ray_cluster, tmp_path) -> None:
    """A `label=checkpoint` evaluation opponent travels to the evaluation task as a policy
    and plays the games `evaluate` plays here."""
    torch.manual_seed(1)
    start = Learner(make_spec(1), device="cpu")
    state = with_config({"learner": start.state_dict()}, {"network": asdict(TINY)})
    save_checkpoint(tmp_path / "checkpoints", 1, state)
    run = RunConfig(eval_every=0, checkpoint_every=0, eval_opponents=("naive", f"start={tmp_path}"))
    spec = make_spec(1, run=run)
    with make_runner(RaySystemConfig(), 1, spec=spec) as runner:
        metrics = runner.evaluate_now(games=2)
        weights = ray.get(runner._published.weights)
    policy = Policy(TINY)
    policy.load_state_dict(weights)
    expected = {}
    for label, opponent in (
        ("naive", "naive"),
        ("start", load_policy(tmp_path / "checkpoints").policy),
    ):
        result = evaluate(policy, opponent, games=2, params=PARAMS, seed=spec.seed)
        expected.update(result.as_metrics(label))
    assert metrics.pop(M.EVAL_ITERATION) == 0.0  # the untrained policy's evaluation
    assert metrics.pop(M.EVAL_SECONDS) > 0.0
    assert metrics == expected


def test_killed_worker_is_replaced_and_training_continues(ray_cluster) -> None:
    killed: list[ray.actor.ActorHandle] = []

    def kill_first_worker(metrics: dict[str, float], iteration: int) -> None:
        if iteration == 1:
            killed.append(runner.workers[0])
            ray.kill(runner.workers[0])

    spec = make_spec(run=RunConfig(eval_every=0))
    runner = make_runner(RaySystemConfig(), spec=spec, hooks=Hooks(row=kill_first_worker))
    try:
        history = runner.run(iterations=4)
        assert runner.version == 4
        assert history[-1][WORKER_RESTARTS] >= 1
        assert runner.workers[0] is not killed[0]
        assert ray.get(runner.workers[0].node.remote())  # the new worker answers
        state = runner.learner.state_dict()
        assert state["version"] == 4
        assert state["agent_steps"] == 4 * 2 * FRAGMENT_STEPS  # no update lost or repeated
    finally:
        runner.close()


def test_ten_workers_share_four_cpus_under_a_strict_lag_bound(ray_cluster, caplog) -> None:
    system = RaySystemConfig(batch_fragments=2, max_policy_lag=0)
    rollout = RolloutConfig(games_per_worker=2, fragment_length=25, chunk_length=25)
    spec = make_spec(10, rollout=rollout, run=RunConfig(eval_every=0))
    with caplog.at_level(logging.WARNING, logger="mappo.distributed.reservation"):
        runner = make_runner(system, spec=spec)
    try:
        assert runner.worker_cpus == pytest.approx(0.3)  # (4 - 1 for the learner) / 10
        assert any("asks for 0.3 CPUs" in record.getMessage() for record in caplog.records)
        assert len(set(ray.get([w.node.remote() for w in runner.workers]))) == 1  # all started
        history = runner.run(iterations=2)
        assert runner.version == 2
        for metrics in history:
            assert metrics[M.POLICY_LAG] == 0
            assert metrics[POLICY_LAG_MAX] == 0
    finally:
        runner.close()


def test_a_slow_learner_holds_back_the_workers(ray_cluster) -> None:
    """Backpressure: with a learner far slower than its 3 workers (30 epochs on 1-fragment
    batches), the driver never holds more than one update's fragments and each worker
    delivers at most one fragment per update; without it every worker kept collecting
    during the update, fragments that could only age out in the object store."""
    system = RaySystemConfig(batch_fragments=1, max_policy_lag=8)
    spec = make_spec(3, ppo=PPOConfig(epochs=30, num_minibatches=4))
    runner = make_runner(system, spec=spec)
    try:
        pool = runner.pool
        assert pool is not None
        for _ in range(3):
            runner.iterate()
            assert len(pool.buffer) <= 1
            busy = sorted([f.slot for f in pool.inflight.values()] + pool.idle)
            assert busy == [0, 1, 2]  # every worker is collecting or waiting for room
        assert pool.idle  # the learner was the slow part: someone had to wait
        assert pool.arrived_fragments <= 3 * (3 + 1)  # a round at start and per update
    finally:
        runner.close()


@ray.remote(num_cpus=0)
class SilentWorker:
    """A rollout worker whose collect calls never finish (a bundle that is never placed)."""

    @ray.method(num_returns=3)
    def collect(self, published: Any) -> tuple[Any, Any, Any]:
        time.sleep(3600)
        return None, None, None


def test_a_pool_whose_workers_stay_silent_says_so_and_gives_up(ray_cluster, monkeypatch, caplog):
    monkeypatch.setattr(pool_module, "WAIT_LOG_SECONDS", 0.2)
    silent = WorkerPool(
        size=2,
        capacity=2,
        spawn=lambda slot, index, avoid: SilentWorker.remote(),
        published=lambda: None,
        timeout_s=0.5,
    )
    try:
        message = r"delivered a fragment for \d+ s \(system.worker_timeout_s=0.5\)"
        with caplog.at_level(logging.INFO), pytest.raises(WorkersLost, match=message):
            silent.gather(learner_version=0, max_policy_lag=4)
        # on their first fragments, the workers are waited for without a warning until the
        # timeout, which warns once before it gives up
        assert "waiting for the workers' first fragments (0 s)" in caplog.text
        warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
        assert len(warnings) == 1
        assert "2 of 2 workers have delivered none" in warnings[0]
    finally:
        silent.close()


def test_the_system_spreads_over_two_nodes(script_report) -> None:
    report = script_report(__file__, "--multinode")
    assert len(report["cluster_nodes"]) == 2
    assert report["learner_node"] == report["driver_node"]
    # the head could hold the learner and both workers (3 CPUs), but SPREAD uses both nodes
    assert {report["learner_node"], *report["worker_nodes"]} == set(report["cluster_nodes"])
    assert report["versions"] == [1, 2]
    assert report["ray_initialized_after_close"] is False  # the runner joined, so it left


def multinode_main() -> None:
    """Two simulated nodes of 3 CPUs on this machine; prints a JSON report.

    The learner (1 CPU) is pinned to the driver's node, the head; the group's SPREAD strategy
    then places the two workers (1 CPU each) so that both nodes hold part of the system.
    """
    from ray.cluster_utils import Cluster

    torch.set_num_threads(1)
    store = 128 * 1024**2
    cluster = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 3, "object_store_memory": store, "include_dashboard": False},
    )
    cluster.add_node(num_cpus=3, object_store_memory=store)
    cluster.wait_for_nodes()
    try:
        runner = make_runner(RaySystemConfig(address=cluster.address))
        try:
            cluster_nodes = sorted(n["NodeID"] for n in ray.nodes() if n["Alive"])
            worker_nodes = ray.get([w.node.remote() for w in runner.workers])
            learner_node = ray.get(runner.learner_actor.node.remote())
            driver_node = ray.get_runtime_context().get_node_id()
            history = runner.run(iterations=2)
        finally:
            runner.close()
        report = {
            "cluster_nodes": cluster_nodes,
            "worker_nodes": worker_nodes,
            "learner_node": learner_node,
            "driver_node": driver_node,
            "versions": [int(m[M.ITERATION]) for m in history],
            "ray_initialized_after_close": ray.is_initialized(),
        }
    finally:
        cluster.shutdown()
    print(json.dumps(report))


def test_a_run_survives_losing_a_worker_node(script_report, tmp_path) -> None:
    report = script_report(__file__, "--node-loss", str(tmp_path))
    assert report["learner_node"] == report["driver_node"]  # pinned: a worker node may go
    assert report["lost_node"] != report["driver_node"]
    assert report["lost_node"] in report["nodes_before"]
    assert report["versions"] == [1, 2, 3, 4, 5]  # no update lost, none repeated
    assert report["agent_steps"] == 5 * 2 * FRAGMENT_STEPS
    assert report["restarts"] >= 1
    # the nodes left had no room for the lost bundle, yet every slot delivers again, and
    # no replacement went to the node that was going
    assert len(report["delivering_after"]) == 3
    assert report["lost_node"] not in report["delivering_after"]
    assert report["lost_node"] not in report["nodes_after"]
    assert report["league_games_after"] > report["league_games_before"]
    assert report["checkpoint_version"] == 5  # a checkpoint after the loss is written
    assert report["resumed_version"] == 5  # and it resumes


def league_games(runner: RayRunner) -> int:
    return sum(ray.get(runner.league.state_dict.remote())["games"].values())


def node_loss_main(out_dir: str) -> None:
    """A head (the driver's node, 2 CPUs) and two worker nodes of 1 CPU; three rollout
    workers of 1 CPU, two fragments per update: the cluster is full.

    The learner and a worker take the head, a worker each worker node. After two updates the
    node of worker 0 is removed (its raylet and object store killed without warning, as a
    machine that goes); the nodes left have no room for its bundle, so its replacement
    starts beside the reservation. The run goes on to update 5, then until every slot has
    delivered a fragment since the loss. Prints a JSON report.
    """
    from ray.cluster_utils import Cluster

    torch.set_num_threads(1)
    store = 128 * 1024**2
    cluster = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 2, "object_store_memory": store, "include_dashboard": False},
    )
    worker_nodes = [cluster.add_node(num_cpus=1, object_store_memory=store) for _ in range(2)]
    cluster.wait_for_nodes()
    report: dict[str, Any] = {}
    try:
        spec = make_spec(3, run=RunConfig(eval_every=0, checkpoint_every=0))
        system = RaySystemConfig(address=cluster.address, batch_fragments=2)
        runner = make_runner(system, spec=spec, out_dir=out_dir)
        try:
            report["driver_node"] = ray.get_runtime_context().get_node_id()
            report["learner_node"] = ray.get(runner.learner_actor.node.remote())
            runner.run(iterations=2)
            report["nodes_before"] = ray.get([w.node.remote() for w in runner.workers])
            report["league_games_before"] = league_games(runner)
            lost = next(n for n in worker_nodes if n.node_id == report["nodes_before"][0])
            report["lost_node"] = lost.node_id
            cluster.remove_node(lost, allow_graceful=False)
            history = runner.run(iterations=5)
            report["versions"] = [1, 2] + [int(m[M.ITERATION]) for m in history]
            report["restarts"] = int(history[-1][WORKER_RESTARTS])
            report["agent_steps"] = runner.learner.state_dict()["agent_steps"]
            saved = runner.save()
            pool = runner.pool
            assert pool is not None
            for _ in range(20):  # the replacement's first fragment, beside the others
                if None not in pool.nodes:
                    break
                runner.iterate()
            report["delivering_after"] = [n for n in pool.nodes if n is not None]
            report["nodes_after"] = ray.get([w.node.remote() for w in runner.workers], timeout=120)
            report["league_games_after"] = league_games(runner)
        finally:
            runner.close()
        report["checkpoint_version"] = load_checkpoint(saved)["learner"]["version"]
        resumed = make_runner(system, spec=spec)
        try:
            resumed.resume(saved)
            report["resumed_version"] = resumed.version
        finally:
            resumed.close()
    finally:
        cluster.shutdown()
    print(json.dumps(report))


if __name__ == "__main__" and "--multinode" in sys.argv:
    multinode_main()
if __name__ == "__main__" and "--node-loss" in sys.argv:
    node_loss_main(sys.argv[-1])
