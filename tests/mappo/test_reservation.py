"""Reserving the Ray system's resources at once: the bundles, waiting while other jobs hold
the CPUs (then starting), failing cleanly after a timeout, and the runner's actors living in
their reservation until `close` gives it back."""

from __future__ import annotations

import threading
import time

import pytest
import ray
from ray.util import placement_group_table
from ray.util.placement_group import placement_group, remove_placement_group

from football_env.params import EnvParams
from mappo.config.learning import NetworkConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.distributed import RayRunner, RaySystemConfig
from mappo.distributed.reservation import (
    LEARNER_BUNDLE,
    NODE_ID_LABEL,
    ReservationTimeout,
    packed_share,
    plan_resources,
    release,
    reserve,
    system_bundles,
    worker_bundle,
)

SPEC = ExperimentSpec(  # 1v1, two workers of 2 games x 25 steps
    env=EnvParams.for_team_size(1),
    network=NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8),
    rollout=RolloutConfig(num_workers=2, games_per_worker=2, fragment_length=25, chunk_length=25),
    run=RunConfig(eval_every=0),
)


def state(group) -> str:
    return placement_group_table(group)["state"]


@pytest.fixture
def all_cpus_held(ray_cluster):
    """Another job's reservation of every CPU of the session cluster."""
    blocker = placement_group([{"CPU": ray_cluster["CPU"]}])
    ray.get(blocker.ready(), timeout=60)
    yield blocker
    remove_placement_group(blocker)


def test_system_bundles_put_the_learner_first_and_then_the_workers() -> None:
    bundles = system_bundles(learner_cpus=1.0, learner_gpus=0, worker_cpus=0.3, num_workers=3)
    assert bundles == [{"CPU": 1.0}, {"CPU": 0.3}, {"CPU": 0.3}, {"CPU": 0.3}]
    assert bundles[LEARNER_BUNDLE] == {"CPU": 1.0}
    assert [worker_bundle(slot) for slot in range(3)] == [1, 2, 3]
    with_gpu = system_bundles(learner_cpus=1.0, learner_gpus=1, worker_cpus=1.0, num_workers=1)
    assert with_gpu == [{"CPU": 1.0, "GPU": 1.0}, {"CPU": 1.0}]


def test_a_cpu_learner_is_pinned_to_the_drivers_node_and_a_gpu_learner_is_not() -> None:
    system = RaySystemConfig(address="auto")
    nodes = {"head": 2.0, "a": 2.0, "b": 2.0}
    cpu = plan_resources(
        system, num_workers=2, cluster_resources={"CPU": 6.0}, node_cpus=nodes, driver_node="head"
    )
    assert cpu.learner_node == "head"
    assert cpu.label_selectors == [{NODE_ID_LABEL: "head"}, {}, {}]
    gpu = plan_resources(
        system,
        num_workers=2,
        cluster_resources={"CPU": 6.0, "GPU": 1.0},
        node_cpus=nodes,
        driver_node="head",
    )
    assert gpu.learner_node is None
    assert gpu.label_selectors == [{}, {}, {}]


def test_a_driver_node_without_cpus_for_the_learner_pins_nothing(caplog) -> None:
    plan = plan_resources(
        RaySystemConfig(address="auto"),
        num_workers=2,
        cluster_resources={"CPU": 4.0},
        node_cpus={"head": 0.0, "a": 4.0},  # a head started with --num-cpus=0
        driver_node="head",
    )
    assert plan.learner_node is None
    assert "too few for the learner" in caplog.text


def test_the_workers_share_fits_node_by_node() -> None:
    # 4 CPUs on two nodes of 2 after losing a third: the learner takes 1 of the head's, and
    # four workers of 0.75 (3 / 4) would not fit (1 + 2 bundles); of 0.6666 they do (1 + 3)
    plan = plan_resources(
        RaySystemConfig(address="auto"),
        num_workers=4,
        cluster_resources={"CPU": 4.0},
        node_cpus={"head": 2.0, "b": 2.0},
        driver_node="head",
    )
    assert plan.learner_cpus == 1.0
    assert plan.worker_cpus == pytest.approx(0.6666)
    assert packed_share(0.75, free=[1.0, 2.0], count=4) == pytest.approx(0.6666)
    assert packed_share(1.0, free=[3.0, 2.0], count=5) == 1.0  # fits as it is
    assert packed_share(0.5, free=[0.0], count=1) == 0.0  # nothing fits anywhere


def test_a_reservation_that_cannot_be_had_fails_and_leaves_nothing_reserved(
    all_cpus_held,
) -> None:
    before = set(placement_group_table())
    with pytest.raises(ReservationTimeout, match=r"did not have 2 CPU free .* within 1 s"):
        reserve([{"CPU": 1.0}, {"CPU": 1.0}], timeout_s=1)
    new = [g for g in placement_group_table() if g not in before]
    assert len(new) == 1
    assert placement_group_table()[new[0]]["state"] == "REMOVED"


def test_a_waiting_reservation_starts_when_the_other_job_ends(all_cpus_held) -> None:
    got = []
    waiter = threading.Thread(target=lambda: got.append(reserve([{"CPU": 2.0}], timeout_s=60)))
    waiter.start()
    time.sleep(1.0)
    assert got == []  # still waiting: the blocker holds every CPU
    remove_placement_group(all_cpus_held)
    waiter.join(timeout=60)
    assert len(got) == 1
    assert state(got[0]) == "CREATED"
    release(got[0])


def test_a_runner_on_a_busy_cluster_fails_with_the_reason(all_cpus_held) -> None:
    system = RaySystemConfig(reserve_timeout_s=1)
    with pytest.raises(ReservationTimeout, match="Other jobs hold them"):
        RayRunner(SPEC, system)
    assert ray.is_initialized()  # the session's instance, not this runner's, stays up


def test_the_runners_actors_live_in_its_reservation_until_close(ray_cluster) -> None:
    runner = RayRunner(SPEC, RaySystemConfig())
    group = runner.actors.reservation
    try:
        assert state(group) == "CREATED"
        bundles = placement_group_table(group)["bundles"]
        assert [b["CPU"] for b in bundles.values()] == [1.0, 1.0, 1.0]  # 2 workers, learner
        assert runner.run(iterations=1)[-1]
    finally:
        runner.close()
    assert state(group) == "REMOVED"
    runner.close()  # a second close does nothing
