# Workers, learner and league in this one process (mappo.loop.local.LocalRunner); no Ray. The
# workers (rollout.num_workers) are stepped one after another.
defaults:
  - /schema/system@_here_
  - _self_
