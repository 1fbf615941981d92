"""The driver's side of Ray: connecting to a cluster, and a view of the learner actor."""

from __future__ import annotations

import functools
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import ray
from ray.actor import ActorHandle

from mappo.config.system import RaySystemConfig
from mappo.distributed.actors import Published
from mappo.distributed.pool import Fragment
from mappo.logs import metrics as M

log = logging.getLogger(__name__)


def connect(system: RaySystemConfig) -> bool:
    """Make sure this process is connected to Ray; True when this call connected it.

    A Ray instance already initialised in this process is used as it is (and whoever
    started it shuts it down). Otherwise `address=None` starts a new embedded local cluster
    of `num_cpus` CPUs (even when another cluster runs on the machine) and "auto" or
    "host:port" joins a running one.
    """
    if ray.is_initialized():
        log.info("using the Ray instance already initialised in this process")
        return False
    if system.address is None:
        # "local": always a new embedded cluster, never one that happens to run here already
        ray.init(address="local", num_cpus=system.num_cpus, include_dashboard=False)
    else:
        ray.init(address=system.address)
    return True


def node_answers(timeout_s: float) -> bool:
    """Whether the cluster says, within `timeout_s`, that this process's node is alive
    (False once a signal has stopped Ray's own processes here too)."""
    here = ray.get_runtime_context().get_node_id()
    answer: list[list[dict]] = []
    # ray.nodes() blocks for good once this node's raylet has died: ask in a daemon thread,
    # which the interpreter does not wait for at exit
    asking = threading.Thread(target=lambda: answer.append(ray.nodes()), daemon=True)
    asking.start()
    asking.join(timeout_s)
    return bool(answer) and any(n["NodeID"] == here and n["Alive"] for n in answer[0])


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


class LearnerView:
    """The learner actor seen from the driver, with the attributes code reads on a `Learner`
    (`version`, `shaping`, `weights()`, `state_dict()`)."""

    def __init__(self, actor: ActorHandle, published: Callable[[], Published]) -> None:
        self._actor = actor
        self._published = published  # the driver's newest registry entry

    @property
    def version(self) -> int:
        return self._published().version

    @property
    def shaping(self) -> bool:
        return self._published().shaping

    def weights(self) -> dict[str, Any]:
        """The published policy weights of `version` (fetched to the driver)."""
        return ray.get(self._published().weights)

    def state_dict(self) -> dict[str, Any]:
        return ray.get(self._actor.state_dict.remote())


@dataclass(frozen=True)
class StoreUsage:
    """Ray's object store summed over the cluster's nodes, as `ray memory --stats-only`
    reports it."""

    used_bytes: int  # in shared memory now
    objects: int  # objects held there now
    capacity_bytes: int  # the stores' size
    spilled_bytes: int  # written to disk since the cluster started (cumulative)


@functools.cache
def _global_state(gcs_address: str) -> Any:
    from ray._private import internal_api

    return internal_api.get_state_from_address(gcs_address)


def object_store_usage() -> StoreUsage | None:
    """The connected cluster's object store now, or None where Ray cannot say.

    Ray has no public call for this: it asks a raylet as `ray memory` does, through
    `ray._private.internal_api` (about 5 ms). A Ray whose private API has moved, or a
    raylet that does not answer, gives None (with a warning, once), and the run goes on."""
    try:
        from ray._private import internal_api

        state = _global_state(ray.get_runtime_context().gcs_address)
        stats = internal_api.get_memory_info_reply(state, timeout_seconds=10.0).store_stats
        return StoreUsage(
            used_bytes=int(stats.object_store_bytes_used),
            objects=int(stats.num_local_objects),
            capacity_bytes=int(stats.object_store_bytes_avail),
            spilled_bytes=int(stats.spilled_bytes_total),
        )
    except Exception as error:  # a private API: any failure means "unknown"
        _warn_once(f"cannot read Ray's object store usage: {type(error).__name__}: {error}")
        return None


@functools.cache
def _warn_once(message: str) -> None:
    log.warning(message)
