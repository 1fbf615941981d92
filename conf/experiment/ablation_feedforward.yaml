# @package _global_
# Training opponents: the policy's own copies only (the Polyak opponent); the bots only in evaluations.
# The ablation of the attention: paper_polyak with the feed-forward encoder (masked mean and
# max pooling of the entity embeddings) in policy and critic.
#   python -m mappo.train experiment=ablation_feedforward
defaults:
  - override /env: 11v11
  - override /network: feedforward
  - override /opponent: polyak  # alpha 0.01, freeze_threshold 0.55
  - override /system: cluster
  - override /logger: wandb_offline

name: ablation_feedforward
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
