"""MA-PPO itself: experience in, better weights out (the networks are in `mappo.networks`).

- `rollout`: a worker plays its games with the team's policy (`RolloutWorker`,
  `collect_fragment`) and cuts trajectory fragments (`trajectory`)
- `players`: who plays a side (the policy, a bot, a server's scripted team)
- `batch`, `losses`, `learner`: fragments to minibatches, the PPO losses, the update
- `curriculum`: reward shaping on until the team scores often enough
"""
