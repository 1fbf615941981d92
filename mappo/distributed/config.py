"""`RaySystemConfig` and the small pure decisions of the Ray system: which resources the
actors ask for and which fragments go into the next update.

No Ray import here: these functions take plain numbers, so they are tested without a cluster.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

LearnerGpu = Literal["auto", "always", "never"]
LEARNER_GPU_MODES: tuple[LearnerGpu, ...] = ("auto", "always", "never")

RESOURCE_STEP = 1e-4  # Ray keeps fractional resources to 4 decimal places


@dataclass(frozen=True)
class RaySystemConfig:
    """Where the Ray system runs and how it feeds the learner.

    - `address`: None starts an embedded local cluster (`ray.init(address="local")`); "auto" or a
      "host:port" joins a running one. A Ray instance already initialised in this process (a
      Hydra Ray launcher job, a test fixture) is used as it is, whatever this says.
    - `num_cpus`: CPUs of the embedded cluster (None: all of this machine); only with
      `address=None`, a joined cluster has its own.
    - `batch_fragments`: fragments per learner update (None: one per rollout worker, as
      `LocalRunner` does; the number of workers is the experiment's, `RolloutConfig`).
    - `max_policy_lag`: fragments collected by a policy more than this many versions behind
      the learner are dropped (0: strictly on-policy).
    - `learner_gpu`: "auto" gives the learner one GPU when the cluster has one, "always"
      requires one, "never" keeps it on CPU.
    - `reserve_timeout_s`: the learner's and workers' resources are reserved at once (one
      placement group, see `reservation`); while other jobs hold them this waits, for good
      when None, else up to this many seconds before failing with a clear error.
    - `worker_timeout_s`: while no rollout worker delivers a fragment (their nodes were
      lost, and no node has room for them), the run waits up to this many seconds, logging
      every minute, then stops with an error (None: waits for good).
    """

    address: str | None = None
    num_cpus: int | None = None
    batch_fragments: int | None = None
    max_policy_lag: int = 4
    learner_gpu: str = "auto"
    reserve_timeout_s: float | None = None
    worker_timeout_s: float | None = 1800.0

    def __post_init__(self) -> None:
        if self.address is not None and (not isinstance(self.address, str) or not self.address):
            raise ValueError(
                f"system.address must be None, 'auto' or 'host:port', got {self.address!r}"
            )
        if self.num_cpus is not None:
            _check_int("num_cpus", self.num_cpus, low=1)
            if self.address is not None:
                raise ValueError(
                    "system.num_cpus sizes the embedded cluster (address=None); a joined "
                    f"cluster ({self.address!r}) has its own CPUs"
                )
        if self.batch_fragments is not None:
            _check_int("batch_fragments", self.batch_fragments, low=1)
        _check_int("max_policy_lag", self.max_policy_lag, low=0)
        if self.learner_gpu not in LEARNER_GPU_MODES:
            raise ValueError(
                f"system.learner_gpu must be one of {LEARNER_GPU_MODES}, got {self.learner_gpu!r}"
            )
        for key in ("reserve_timeout_s", "worker_timeout_s"):
            timeout = getattr(self, key)
            if timeout is not None and (isinstance(timeout, bool) or not timeout > 0):
                raise ValueError(f"system.{key} must be a number > 0 or null, got {timeout!r}")

    def fragments_per_update(self, num_workers: int) -> int:
        """Fragments the learner takes per update when `num_workers` workers collect."""
        return self.batch_fragments if self.batch_fragments is not None else num_workers


def _check_int(key: str, value: object, *, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"system.{key} must be an integer >= {low}, got {value!r}")


def learner_num_gpus(*, mode: str, cluster_resources: Mapping[str, float]) -> int:
    """GPUs the learner actor asks for: 1 or 0.

    An actor asking for a GPU that the cluster does not have waits forever, so "auto" asks
    only when `cluster_resources` (as `ray.cluster_resources()` gives them) hold one, and
    "always" fails at once without one.
    """
    if mode not in LEARNER_GPU_MODES:
        raise ValueError(f"learner_gpu must be one of {LEARNER_GPU_MODES}, got {mode!r}")
    has_gpu = cluster_resources.get("GPU", 0.0) >= 1
    if mode == "always" and not has_gpu:
        raise RuntimeError(
            "system.learner_gpu='always' but the Ray cluster has no GPU "
            f"(resources: {dict(cluster_resources)}); use 'auto' or 'never'"
        )
    return 1 if has_gpu and mode != "never" else 0


def split_cpus(*, total: float, num_workers: int) -> tuple[float, float]:
    """CPUs of the learner and of each rollout worker, fitted into `total` cluster CPUs.

    Each wants one. When `total < 1 + num_workers` the learner keeps one CPU (half of
    `total` if that is less) and the workers share the rest equally, rounded down to Ray's
    resource step, so that every actor starts instead of waiting for CPUs that never come.
    """
    if num_workers < 1:
        raise ValueError(f"num_workers must be >= 1, got {num_workers}")
    if not total > 0:
        raise RuntimeError(f"the Ray cluster has no CPUs (total {total})")
    learner = min(1.0, total / 2)
    worker = min(1.0, (total - learner) / num_workers)
    return learner, _round_down(worker)


def _round_down(value: float) -> float:
    # the small epsilon keeps exact quotients (3 / 10 = 0.29999...) at their decimal value
    return math.floor(value / RESOURCE_STEP + 1e-6) * RESOURCE_STEP


def select_batch(
    *,
    versions: Sequence[int],
    learner_version: int,
    batch_fragments: int,
    max_policy_lag: int,
) -> tuple[list[int], list[int]]:
    """Which waiting fragments go into the next update, and which are too stale to keep.

    `versions[i]` is the policy version that collected waiting fragment i. A fragment is stale
    when its lag `learner_version - versions[i]` is outside `[0, max_policy_lag]`. Of the
    others, the `batch_fragments` freshest are chosen (ties: the earlier arrival first), or
    none while fewer are waiting. Returns `(chosen, stale)`, lists of indices into `versions`.
    """
    stale = [i for i, v in enumerate(versions) if not 0 <= learner_version - v <= max_policy_lag]
    dropped = set(stale)
    fresh = sorted(
        (i for i in range(len(versions)) if i not in dropped), key=lambda i: -versions[i]
    )
    chosen = fresh[:batch_fragments] if len(fresh) >= batch_fragments else []
    return chosen, stale
