# @package _global_
# Rollout workers, learner and league as Ray actors (mappo.distributed.RayRunner) on a running
# cluster: `ray start --head` (and `ray start --address=<head>` on more nodes) first.
# The Ray keys (system.address .. system.worker_timeout_s): mappo/config/system.py, RaySystemConfig.
defaults:
  - /schema/system@system
  - _self_

system:
  runner: ray
  address: auto  # join the running cluster; null: start one in this process
rollout:
  num_workers: 10  # rollout worker actors, one CPU each (the paper's 10)
