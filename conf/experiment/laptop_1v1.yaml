# @package _global_
# 1 vs 1 on a laptop's CPU in 20 minutes of wall clock (run.max_minutes), evaluations included.
# The settings of laptop_2v2 (see there for why) at one player a side (at 1v1 `teamwork`
# plays as `naive`). Measured on 2 cores, 2 seeds, with random and naive as the only bots
# in the league: 0.39 and 0.19 against naive after 20 minutes (about 765 updates); the goal
# of issue 13 (>= 0.85) is not reached yet.
#   python -m mappo.train experiment=laptop_1v1
defaults:
  - override /env: 1v1  # spawn: random
  - override /network: attention
  - override /opponent: league_laptop  # 20 snapshots, the latest policy, the three bots
  - override /system: local
  - override /logger: wandb_offline

name: laptop_1v1
iterations: 100000  # the wall-clock budget ends the run

network:
  hidden_size: 64
  embed_size: 32
  num_heads: 2
  lstm_size: 64

ppo:
  lr: 1.0e-3
  num_minibatches: 8
  entropy_coef: 0.0

curriculum:
  threshold: 1.0  # shaping stays on for the whole run (see laptop_2v2)

system:
  num_workers: 1
  games_per_worker: 32
  fragment_length: 100
  chunk_length: 25
  device: cpu
  torch_threads: 1

run:
  max_minutes: 20
  eval_every: 50
  eval_games: 100
  checkpoint_every: 50
  keep_checkpoints: 5
