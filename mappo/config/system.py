"""Where a run's processes go: the `system` config group, as two dataclasses.

`SystemConfig` says which runner (`"local"`: everything in this process; `"ray"`: Ray
actors) and where the learner computes; `RaySystemConfig` the Ray system's own settings,
which the local runner does not use. How many workers collect, and the games and fragments
they play, is the experiment's (`mappo.config.spec.RolloutConfig`, the `rollout` keys).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

RunnerKind = Literal["local", "ray"]
RUNNERS: tuple[RunnerKind, ...] = ("local", "ray")


@dataclass(frozen=True)
class SystemConfig:
    """Which runner, and the learner's device.

    `runner="local"` wires workers, learner and league in this process (`LocalRunner`);
    `runner="ray"` runs them as Ray actors (`mappo.distributed.RayRunner`), configured by the
    `RaySystemConfig` keys of the same group.
    """

    runner: RunnerKind = "local"
    device: str | None = None  # the learner's torch device; None: cuda if present, else cpu
    torch_threads: int | None = None  # torch threads of this process; None: torch's default

    def __post_init__(self) -> None:
        if self.runner not in RUNNERS:
            raise ValueError(f"system.runner must be one of {RUNNERS}, got {self.runner!r}")
        if self.torch_threads is not None and self.torch_threads < 1:
            raise ValueError(f"system.torch_threads must be >= 1 or null, got {self.torch_threads}")


LearnerGpu = Literal["auto", "always", "never"]
LEARNER_GPU_MODES: tuple[LearnerGpu, ...] = ("auto", "always", "never")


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
    learner_gpu: LearnerGpu = "auto"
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
