"""The Ray system: rollout worker actors, one learner actor, one league actor.

This package is the only place that wraps the plain classes with `ray.remote` (`actors`);
`RayRunner` (`runner`) drives them with the surface of `mappo.loop.local.LocalRunner`.

    with RayRunner(ExperimentSpec(env=EnvParams.for_team_size(2)), RaySystemConfig()) as runner:
        runner.run(iterations=100)

Data flow of one fragment:

    driver ── collect.remote(Published(version, shaping, weights_ref)) ──► worker
    worker ── sample / fetch_weights (cached by id, version) ──► league
    worker ── ray.get(weights_ref), only when the version changed
    worker ── record.remote(results) ──► league
    worker ──► (trajectories_ref, info_ref, state_ref)   three return objects
    driver ── ray.wait(info refs) ── ray.get(info) ── resubmit collect (when there is room)
    driver ── keeps each worker's newest state_ref; a checkpoint resolves them
    driver ── learner.update.remote([trajectories_ref, ...]) ──► learner ── ray.get(refs)
    learner ── ray.put(new weights) ──► Published(version + 1) ──► driver (the registry)
    driver ── on_learner_update.remote(weights_ref, version) ──► league

The driver keeps one collect call in flight per worker instead of running loops inside the
workers: a dead worker then shows up as a `RayActorError` on exactly one reference the driver
waits for anyway, weights and the shaping flag travel with each call (no worker ever waits
for the learner), and nothing needs a stop signal. The learner takes the freshest
`batch_fragments` fragments that are ready, never a particular worker's; fragments more than
`max_policy_lag` versions old are dropped and counted. The driver holds at most one update's
worth of fragments: a worker whose fragment arrives while that buffer is full waits for the
learner's next batch before it collects again (backpressure), so a slow learner bounds the
object store instead of filling it with fragments that would age out.
"""

from mappo.config.system import RaySystemConfig
from mappo.distributed.config import (
    learner_num_gpus,
    select_batch,
    split_cpus,
)
from mappo.distributed.runner import RayRunner
from mappo.distributed.session import LearnerView, connect
from mappo.logs.metrics import DROPPED_FRAGMENTS, LOST_FRAGMENTS, POLICY_LAG_MAX, WORKER_RESTARTS

__all__ = [
    "DROPPED_FRAGMENTS",
    "LOST_FRAGMENTS",
    "POLICY_LAG_MAX",
    "WORKER_RESTARTS",
    "LearnerView",
    "RayRunner",
    "RaySystemConfig",
    "connect",
    "learner_num_gpus",
    "select_batch",
    "split_cpus",
]
