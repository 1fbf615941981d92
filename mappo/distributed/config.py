"""The small pure decisions of the Ray system (`mappo.config.system.RaySystemConfig` configures it):
which resources the actors ask for and which fragments go into the next update.

No Ray import here: these functions take plain numbers, so they are tested without a cluster.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from mappo.config.system import LEARNER_GPU_MODES

RESOURCE_STEP = 1e-4  # Ray keeps fractional resources to 4 decimal places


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
