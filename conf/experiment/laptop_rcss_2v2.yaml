# @package _global_
# Training opponents: the handcrafted bots (chaser, the server's rcss_naive rule, among them)
# as well as snapshots and the latest policy (league_laptop); on the server the result is
# what counts, so the bots are not held out here.
# 2 vs 2 for the RoboCup server, trained in football_env with the server's physics
# (env=2v2_rcss) on a laptop's CPU, then played on rcssserver 19:
#   python -m mappo.train experiment=laptop_rcss_2v2
#   python -m mappo.evaluate simulator.name=rcss team_size=2 games=200 batch=4 \
#       teams=[rcss_naive,mine:outputs/laptop_rcss_2v2/<run>]
# - kick_aim: goal. The server's kick is a command with a direction; [move, rotate] actions
#   kick where the player faces unless told otherwise, and by the server's rules such kicks
#   seldom score (0.08 goals a game between two naive teams in 400 cycles). With kicks aimed
#   at the goal centre, as rcss_naive kicks, the policy learns where to run; the kick itself
#   is scripted (the chaser bot alone, with these kicks, beats rcss_naive on the server).
# - The rest as laptop_2v2: shaping on for the whole run, 128 games x 100 steps an update,
#   2 PPO epochs, the small attention network, one process, one torch thread.
defaults:
  - override /env: 2v2_rcss  # spawn: random; the server's pitch, players, ball and noise
  - override /network: attention
  - override /opponent: league_rcss  # league_laptop (20 snapshots, the latest policy) + chaser
  - override /system: local
  - override /logger: wandb_offline

name: laptop_rcss_2v2
iterations: 100000  # the wall-clock budget ends the run

env:
  kick_aim: goal

network:
  hidden_size: 64
  embed_size: 32
  num_heads: 2
  lstm_size: 64

ppo:
  lr: 1.0e-3
  epochs: 2
  num_minibatches: 8
  entropy_coef: 0.0

curriculum:
  threshold: 1.0  # shaping stays on for the whole run

rollout:
  num_workers: 1
  games_per_worker: 128
  fragment_length: 100
  chunk_length: 25

system:
  device: cpu
  torch_threads: 1

run:
  max_minutes: 90
  eval_every: 50
  eval_games: 100
  eval_opponents: [chaser, naive, teamwork]
  checkpoint_every: 50
  keep_checkpoints: 5
