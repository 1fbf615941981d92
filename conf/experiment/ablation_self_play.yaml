# @package _global_
# Training opponents: the policy's own copies only (the latest policy); the bots only in evaluations.
# The ablation of the opponent scheme: paper_polyak with plain self-play (the opponent is
# always the latest policy) instead of the Polyak-averaged opponent.
#   python -m mappo.train experiment=ablation_self_play
defaults:
  - override /env: 11v11
  - override /network: attention
  - override /opponent: self_play
  - override /system: cluster
  - override /logger: wandb_offline

name: ablation_self_play
iterations: 10000

ppo:
  clip: 0.1
  epochs: 5

run:
  eval_every: 50
  eval_games: 100
  checkpoint_every: 50
  keep_checkpoints: 5

rollout:
  num_workers: 10
  fragment_length: 400
