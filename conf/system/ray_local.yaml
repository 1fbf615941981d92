# @package _global_
# Rollout workers, learner and league as Ray actors (mappo.distributed.RayRunner) on a Ray
# cluster started inside this process (or the one already initialised, e.g. in a
# hydra-ray-launcher job). Worker CPU requests shrink to fit a machine with fewer cores.
# The Ray keys (system.address .. system.worker_timeout_s): mappo/config/system.py, RaySystemConfig.
defaults:
  - /schema/system@system
  - _self_

system:
  runner: ray
rollout:
  num_workers: 2  # rollout worker actors
