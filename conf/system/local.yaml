# Workers, learner and league in this one process (mappo.runner.LocalRunner); no Ray.
defaults:
  - /schema/system@_here_
  - _self_

runner: local
num_workers: 1  # rollout workers, stepped one after another
games_per_worker: 16  # games each worker plays at once (one batched forward pass per team)
fragment_length: 400  # steps per trajectory fragment (400: one full episode)
chunk_length: 25  # steps per recurrent training chunk; divides fragment_length
device: null  # the learner's torch device; null: cuda when present, else cpu
torch_threads: null  # torch threads of this process; null: torch's default
