"""All of a training system's resources reserved at once, as one Ray placement group.

    plan = plan_resources(system, num_workers=2, cluster_resources=ray.cluster_resources())
    group = reserve(plan.bundles, timeout_s=None, label_selectors=plan.label_selectors)
    start_learner(..., scheduling=in_bundle(group, LEARNER_BUNDLE))
    start_rollout_worker(..., scheduling=in_bundle(group, worker_bundle(slot)))
    release(group)                               # when the actors are gone

Actors that each ask the cluster for their own CPUs can deadlock when two training jobs start
on a small cluster at once (two sweep jobs of hydra-ray-launcher): each job gets some of its
actors placed, and both wait for good for CPUs the other holds. A placement group is placed
whole or not at all, so the second job simply waits until the first one ends (and says so
in the log), or gives up after `timeout_s` with an error that says why.

Node loss. Without a GPU the learner's bundle is pinned to the driver's node (the head, for a
`ray job submit` job), where the league actor lives too: losing any other node costs rollout
workers only, whose bundles Ray places again on the nodes left when they have room (or when
the node comes back). `worker_placement` puts a replacement into its bundle when that is on
a live node, and otherwise beside the group on the nodes left, sharing their cores, so the
run keeps its worker count on a cluster that has lost the room for it; never on a node that
is going (Ray reports a node dead some seconds after its workers stop answering). A GPU
learner goes where the GPU is; losing that node, or the driver's, ends the run (`resume=`
continues it).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import ray
from ray.exceptions import GetTimeoutError
from ray.util.placement_group import (
    PlacementGroup,
    placement_group,
    placement_group_table,
    remove_placement_group,
)
from ray.util.scheduling_strategies import (
    NodeAffinitySchedulingStrategy,
    PlacementGroupSchedulingStrategy,
)

from mappo.config.system import RaySystemConfig
from mappo.distributed.config import (
    RESOURCE_STEP,
    learner_num_gpus,
    split_cpus,
)

log = logging.getLogger(__name__)

Bundle = dict[str, float]

WAIT_LOG_SECONDS = 30.0  # how often a waiting reservation says what it waits for


class ReservationTimeout(RuntimeError):
    """The cluster did not have the system's resources free within the timeout."""


LEARNER_BUNDLE = 0  # the learner's bundle comes first, then one per rollout worker
NODE_ID_LABEL = "ray.io/node-id"  # the label every Ray node carries with its node id


def worker_bundle(slot: int) -> int:
    """The bundle index of rollout worker `slot`."""
    return LEARNER_BUNDLE + 1 + slot


@dataclass(frozen=True)
class ResourcePlan:
    """What the learner and each worker ask for, the bundles that reserve it all, and the
    node the learner is pinned to (None: anywhere its bundle fits)."""

    learner_cpus: float
    learner_gpus: int
    worker_cpus: float
    bundles: list[Bundle]
    learner_node: str | None = None

    @property
    def label_selectors(self) -> list[dict[str, str]]:
        """Per bundle, the node labels it must be placed on (`placement_group`'s
        `bundle_label_selector`): the learner's node, nothing for the workers."""
        pinned = {} if self.learner_node is None else {NODE_ID_LABEL: self.learner_node}
        return [pinned] + [{} for _ in self.bundles[1:]]


def plan_resources(
    system: RaySystemConfig,
    *,
    num_workers: int,
    cluster_resources: Mapping[str, float],
    node_cpus: Mapping[str, float] | None = None,
    driver_node: str | None = None,
) -> ResourcePlan:
    """The learner's GPU (`learner_num_gpus`) and CPUs fitted into the cluster's total
    beside `num_workers` rollout workers (`split_cpus`, with a warning when workers get less
    than a CPU each).

    With the alive nodes' CPUs (`node_cpus`, see `alive_node_cpus`) the workers' share also
    fits node by node: 4 CPUs on two nodes of 2 hold a learner of 1 and three workers of
    0.75, not four (`packed_share`). A CPU learner is pinned to `driver_node` when that node
    has the CPUs for it (see the module docstring)."""
    total = cluster_resources.get("CPU", 0.0)
    gpus = learner_num_gpus(mode=system.learner_gpu, cluster_resources=cluster_resources)
    learner_cpus, worker_cpus = split_cpus(total=total, num_workers=num_workers)
    pin = None
    if not gpus and driver_node is not None and node_cpus is not None:
        if node_cpus.get(driver_node, 0.0) >= learner_cpus:
            pin = driver_node
        else:
            log.warning(
                "the driver's node has %g CPUs, too few for the learner's %g: the learner "
                "goes wherever its bundle fits, and losing that node ends the run",
                node_cpus.get(driver_node, 0.0),
                learner_cpus,
            )
    if node_cpus:
        free = dict(node_cpus)
        learner_node = pin or max(free, key=lambda node: free[node])  # GPU: a guess
        free[learner_node] = max(0.0, free[learner_node] - learner_cpus)
        worker_cpus = packed_share(worker_cpus, free=list(free.values()), count=num_workers)
    if worker_cpus < 1:
        log.warning(
            "the cluster has %g CPUs for the learner and %d rollout workers: each worker "
            "asks for %g CPUs instead of 1 (they share cores)",
            total,
            num_workers,
            worker_cpus,
        )
    bundles = system_bundles(
        learner_cpus=learner_cpus,
        learner_gpus=gpus,
        worker_cpus=worker_cpus,
        num_workers=num_workers,
    )
    return ResourcePlan(learner_cpus, gpus, worker_cpus, bundles, learner_node=pin)


def packed_share(share: float, *, free: Sequence[float], count: int) -> float:
    """The largest CPU share up to `share` (in Ray's 0.0001 steps) of which `count` bundles
    fit into nodes with `free` CPUs, each node holding whole bundles (0.0 if none does)."""

    def fits(steps: int) -> bool:
        size = steps * RESOURCE_STEP
        return sum(math.floor(cpus / size + 1e-6) for cpus in free) >= count

    high = round(share / RESOURCE_STEP)
    if fits(high):
        return share
    low = 0  # fits(low) stands for "no share is too small"; fits(high) is False
    while high - low > 1:
        middle = (low + high) // 2
        low, high = (middle, high) if fits(middle) else (low, middle)
    return low * RESOURCE_STEP


def alive_node_cpus() -> dict[str, float]:
    """The CPUs of every alive node of the cluster, by node id."""
    return {
        node["NodeID"]: float(node["Resources"].get("CPU", 0.0))
        for node in ray.nodes()
        if node["Alive"]
    }


def system_bundles(
    *, learner_cpus: float, learner_gpus: int, worker_cpus: float, num_workers: int
) -> list[Bundle]:
    """The learner's bundle (`LEARNER_BUNDLE`), then one per rollout worker (`worker_bundle`).

    The group's SPREAD strategy places bundles in order, each on the node holding fewest of
    the group so far: the learner's node (pinned, or the GPU's) is taken first, and the
    workers spread over the nodes from there.
    """
    learner: Bundle = {"CPU": learner_cpus}
    if learner_gpus:
        learner["GPU"] = float(learner_gpus)
    return [learner] + [{"CPU": worker_cpus} for _ in range(num_workers)]


def reserve(
    bundles: list[Bundle],
    *,
    timeout_s: float | None,
    name: str = "",
    label_selectors: list[dict[str, str]] | None = None,
) -> PlacementGroup:
    """A placement group holding `bundles` (each on a node with the labels of its
    `label_selectors` entry, when given), once the cluster has them all free.

    `timeout_s=None` waits as long as it takes (logging every `WAIT_LOG_SECONDS`); otherwise
    a `ReservationTimeout` after `timeout_s`, with nothing left reserved. Waiting goes
    through `ray.get`, so a Ray task that calls this (a launcher job) gives its own CPU back
    meanwhile, and that CPU can be part of the reservation.
    """
    group = placement_group(
        bundles, strategy="SPREAD", name=name, bundle_label_selector=label_selectors
    )
    begin = time.monotonic()
    while True:
        waited = time.monotonic() - begin
        step = WAIT_LOG_SECONDS if timeout_s is None else min(WAIT_LOG_SECONDS, timeout_s - waited)
        try:
            ray.get(group.ready(), timeout=max(step, 0.0))
            return group
        except GetTimeoutError:
            pass
        waited = time.monotonic() - begin
        need = _total(bundles)
        free = {k: ray.available_resources().get(k, 0.0) for k in need}
        if timeout_s is not None and waited >= timeout_s:
            remove_placement_group(group)
            raise ReservationTimeout(
                f"the Ray cluster did not have {_describe(need)} free for the training "
                f"system within {timeout_s:g} s (free now: {_describe(free)}; cluster: "
                f"{_describe({k: ray.cluster_resources().get(k, 0.0) for k in need})}). Other "
                "jobs hold them: give the cluster more CPUs, run fewer jobs at once, or set "
                "system.reserve_timeout_s=null to wait for them"
            )
        log.warning(
            "waited %.0f s for %s for the training system (free: %s); other jobs hold "
            "them, so this one starts when they end",
            waited,
            _describe(need),
            _describe(free),
        )


def in_bundle(group: PlacementGroup, index: int) -> PlacementGroupSchedulingStrategy:
    """The scheduling strategy that puts an actor into bundle `index` of `group`."""
    return PlacementGroupSchedulingStrategy(
        placement_group=group, placement_group_bundle_index=index
    )


@dataclass(frozen=True)
class Placement:
    """Where a rollout worker starts: a Ray `scheduling_strategy`, the CPUs it asks for, and
    the node it goes to (None: its bundle's, once Ray has placed it)."""

    scheduling: PlacementGroupSchedulingStrategy | NodeAffinitySchedulingStrategy
    num_cpus: float
    node: str | None


def worker_placement(
    group: PlacementGroup,
    index: int,
    *,
    cpus: float,
    avoid: frozenset[str] = frozenset(),
    workers_on: Mapping[str, int] | None = None,
) -> Placement:
    """Where the worker of bundle `index` of `group` (`cpus` each) starts.

    In its bundle while Ray has it on a live node outside `avoid` (nodes that may be going).
    A bundle lost with its node that Ray could not place again (the nodes left lack the room)
    would hold its worker back for good: the worker then starts beside the group, asking for
    no CPU (it shares the cores of a node the run already uses), on the live node outside
    `avoid` with the fewest of the run's workers per CPU (`workers_on`: node -> workers).
    With no live node outside `avoid`, the bundle (nothing better is known).
    """
    nodes = alive_node_cpus()
    home = placement_group_table(group).get("bundles_to_node_id", {}).get(index)
    usable = {node: n for node, n in nodes.items() if node not in avoid and n > 0}
    if (home in nodes and home not in avoid) or not usable:
        return Placement(in_bundle(group, index), cpus, home if home in nodes else None)
    load = workers_on or {}
    node = min(usable, key=lambda node: (load.get(node, 0) / usable[node], node))
    return Placement(NodeAffinitySchedulingStrategy(node_id=node, soft=False), 0.0, node)


def release(group: PlacementGroup) -> None:
    """Give the group's resources back (its actors must be gone or be killed with it)."""
    remove_placement_group(group)


def _total(bundles: list[Bundle]) -> Bundle:
    total: Bundle = {}
    for bundle in bundles:
        for key, value in bundle.items():
            total[key] = total.get(key, 0.0) + value
    return total


def _describe(resources: Bundle) -> str:
    return ", ".join(f"{value:g} {key}" for key, value in sorted(resources.items()))
