# @package _global_
# Training opponents: the handcrafted bots as well as snapshots and the latest policy (league_laptop).
# 1 vs 1 on a laptop's CPU in 20 minutes of wall clock (run.max_minutes), evaluations included.
# The settings of laptop_2v2 (see there for why) at one player a side (at 1v1 `teamwork`
# plays as `naive`), but 128 games per update instead of 32. At 1v1 an update's cost is
# mostly per-operation overhead, so four times the games cost about twice the time (learner
# 3.9k -> 7.1k agent-steps/s, collection 10k -> 28k; benchmarks/learner_throughput.py), and
# the larger batches learn faster per minute: with 32 games the two seeds scored 0.34 and
# 0.20 against naive after 20 minutes (200-game tournaments), with 128 games
# 0.985 and 0.915 (first 0.85 in training after 5.6 and 8.9 minutes). README, Learning.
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

rollout:
  num_workers: 1
  games_per_worker: 128  # see above
  fragment_length: 100
  chunk_length: 25

system:
  device: cpu
  torch_threads: 1

run:
  max_minutes: 20
  eval_every: 50
  eval_games: 100
  checkpoint_every: 50
  keep_checkpoints: 5
