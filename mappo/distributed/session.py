"""The driver's side of Ray: connecting to a cluster, and a view of the learner actor."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import ray
from ray.actor import ActorHandle

from mappo.distributed.actors import Published
from mappo.distributed.config import RaySystemConfig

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
