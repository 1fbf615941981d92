# @package _global_
# Training opponents: the handcrafted bots as well as snapshots and the start team (league_keep_first).
# A football_env team fine-tuned on the official RoboCup 2D server (rcssserver 19 on PATH, or
# simulator.binary=): 2v2, football_env's [move, rotate] actions (simulator.action_mode
# simple), sized for a laptop's CPU. Start it from a laptop_2v2 run (the same network):
#   python -m mappo.train experiment=rcss_2v2_transfer init_from=outputs/laptop_2v2/<date>
# Evaluated against the server's naive team (rcss_naive) and the team it started from
# (init). The settings are laptop_11v11's for a team that already plays (README, RoboCup):
# - the team it started from stays in the league (league_keep_first), with the three
#   football_env bots playing through the bridge;
# - 2 PPO epochs at half laptop_2v2's learning rate, falling linearly to a tenth over the
#   budget (ppo.lr_schedule);
# - shaping kept on, and with it set pieces skipped (simulator.set_pieces: auto), as in
#   training on football_env;
# - rcss_2v2_polyak's batch: 8 servers in one worker stepped together, 100-cycle fragments.
# Measured (2 cores, two seeds at once, 125 updates each): it made both teams worse against
# rcss_naive, 0.215 -> 0.147 and 0.140 -> 0.098 (200 games each; README, RoboCup): 8 games
# an update at this rate move the policy away from its start. Not a recipe yet.
defaults:
  - override /env: rcss_2v2  # spawn: random; set_pieces: auto
  - override /network: attention
  - override /opponent: league_keep_first
  - override /system: local
  - override /logger: wandb_offline

name: rcss_2v2_transfer
iterations: 100000  # the wall-clock budget ends the run

network:
  hidden_size: 64
  embed_size: 32
  num_heads: 2
  lstm_size: 64

ppo:
  lr: 5.0e-4
  lr_schedule: linear
  lr_end_factor: 0.1
  epochs: 2
  num_minibatches: 4
  entropy_coef: 0.0

curriculum:
  threshold: 1.0  # shaping stays on

rollout:
  num_workers: 1
  games_per_worker: 8
  fragment_length: 100
  chunk_length: 25

system:
  device: cpu
  torch_threads: 1

run:
  max_minutes: 30
  eval_every: 25
  eval_games: 20
  eval_opponents: [rcss_naive, init]
  checkpoint_every: 25
  keep_checkpoints: 5
