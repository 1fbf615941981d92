# Rollout workers, learner and league as Ray actors (mappo.distributed.RayRunner) on a Ray
# cluster started inside this process (or the one already initialised, e.g. in a
# hydra-ray-launcher job). Worker CPU requests shrink to fit a machine with fewer cores.
defaults:
  - /schema/system@_here_
  - _self_

runner: ray
address: null  # start an embedded cluster in this process
num_cpus: null  # CPUs of the embedded cluster; null: the machine's
num_workers: 2  # rollout worker actors
games_per_worker: 16  # games each worker plays at once (one batched forward pass per team)
fragment_length: 400  # steps per trajectory fragment (400: one full episode)
chunk_length: 25  # steps per recurrent training chunk; divides fragment_length
batch_fragments: null  # fragments per learner update; null: num_workers
max_policy_lag: 4  # fragments collected more than this many versions ago are dropped
learner_gpu: auto  # auto: a GPU when the cluster has one; always; never
reserve_timeout_s: null  # seconds to wait while other jobs hold the CPUs; null: wait
worker_timeout_s: 1800  # stop when no worker delivers a fragment this long (lost nodes); null: wait
device: null  # the learner's torch device; null: cuda with a GPU, else cpu
torch_threads: null  # torch threads of the driver process; null: torch's default
