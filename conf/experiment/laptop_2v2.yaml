# @package _global_
# 2 vs 2 on a laptop's CPU (1,000 updates took 26 minutes on 2 cores): players spawn anywhere in
# their half, so the policy also plays from 11v11 kick-off spots (transfer: evaluate it at
# team_size=11). Opponents: `league_mixed` (its own snapshots, the latest policy, the random
# and naive teams); a small attention network and the fast small-run PPO settings.
#   python -m mappo.train experiment=laptop_2v2
defaults:
  - override /env: 2v2  # spawn: random
  - override /network: attention
  - override /opponent: league_mixed  # snapshots, the latest policy, random and naive
  - override /system: local
  - override /logger: wandb_offline

name: laptop_2v2
iterations: 1000

network:
  hidden_size: 64
  embed_size: 32
  num_heads: 2
  lstm_size: 64

ppo:
  lr: 1.0e-3
  num_minibatches: 8
  entropy_coef: 0.0

system:
  num_workers: 1
  games_per_worker: 32
  fragment_length: 100
  chunk_length: 25
  device: cpu
  torch_threads: 1

run:
  eval_every: 50
  eval_games: 100
  checkpoint_every: 50
  keep_checkpoints: 5
