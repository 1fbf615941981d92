# @package _global_
# Training opponents: the policy's own copies only (the Polyak opponent); the bots only in evaluations.
# 11 vs 11 against a Polyak-averaged opponent (alpha = 0.01, frozen below a 0.55 mean
# outcome), attention networks, 10 rollout workers and a GPU learner on a Ray cluster: the
# paper's setup (Smit et al., 2023). Values the paper does not give (games per worker,
# iterations) are budgets, not paper values.
#   ray start --head && python -m mappo.train experiment=paper_polyak
defaults:
  - override /env: 11v11
  - override /network: attention
  - override /opponent: polyak  # alpha 0.01, freeze_threshold 0.55
  - override /system: cluster
  - override /logger: wandb_offline

name: paper_polyak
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
  fragment_length: 400  # one full episode per fragment
