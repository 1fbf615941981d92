"""`small_spec`: the `ExperimentSpec` of a test that builds a `RolloutWorker` or a `Learner`
alone, from the few settings the test is about.

    RolloutWorker(small_spec(PARAMS, network=NET, games_per_worker=3), index=5)  # seed 5
    Learner(small_spec(network=NET, seed=1), device="cpu")

Keywords are fields of `ExperimentSpec` or of `RolloutConfig`; the env is 1v1 unless given.
With the spec's seed 0, worker `index` plays seed `index` (`ExperimentSpec.worker_seed`).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from football_env.params import EnvParams
from mappo.config.spec import ExperimentSpec, RolloutConfig

_ROLLOUT = {field.name for field in fields(RolloutConfig)}


def small_spec(env: EnvParams | None = None, **settings: Any) -> ExperimentSpec:
    """`env` (1v1 when None) and `settings`, each given to `RolloutConfig` if it is one of its
    fields and to `ExperimentSpec` otherwise."""
    rollout = {key: settings.pop(key) for key in _ROLLOUT & settings.keys()}
    return ExperimentSpec(
        env=env or EnvParams.for_team_size(1), rollout=RolloutConfig(**rollout), **settings
    )
