# @package _global_
# Training opponents: the handcrafted bots (chaser, the server's rcss_naive rule, among them),
# snapshots, the latest policy and the 2v2 team it started from (league_rcss_keep_first);
# on the server the result is what counts, so the bots are not held out here.
# 11 vs 11 for the RoboCup server, trained in football_env with the server's physics
# (env=11v11_rcss) on a laptop's CPU from the server's 2v2 team, then played on rcssserver 19:
#   python -m mappo.train experiment=laptop_rcss_11v11 init_from=zoo:rcss_2v2
#   python -m mappo.evaluate simulator.name=rcss team_size=11 games=100 batch=2 \
#       teams=[rcss_naive,mine:outputs/laptop_rcss_11v11/<run>]
# The budget: laptop_rcss_2v2's 90 minutes and this run's 90, 3 hours in all.
# - kick_aim: goal, as laptop_rcss_2v2 (the kick itself is scripted, the policy learns where
#   to run).
# - As laptop_11v11 otherwise: 2 workers of 24 games x 100 steps (two league opponents an
#   update), 2 PPO epochs, the learning rate falling to a tenth over the budget, the team it
#   started from kept in the league and evaluated against (`init`), no reward for running at
#   the ball (paid to all eleven players, it pays a swarm).
defaults:
  - override /env: 11v11_rcss  # spawn: formation (the kick-off spots, as the bridge places them)
  - override /network: attention
  - override /opponent: league_rcss_keep_first  # league_rcss, the starting team kept
  - override /system: local
  - override /logger: wandb_offline

name: laptop_rcss_11v11
iterations: 100000  # the wall-clock budget ends the run

network:
  hidden_size: 64
  embed_size: 32
  num_heads: 2
  lstm_size: 64

env:
  kick_aim: goal
  player_reward_weight: 0.0

ppo:
  lr: 5.0e-4
  lr_schedule: linear  # to lr_end_factor x lr when run.max_minutes is spent
  lr_end_factor: 0.1
  epochs: 2
  num_minibatches: 8
  entropy_coef: 0.0

curriculum:
  threshold: 1.0  # shaping stays on for the whole run

rollout:
  num_workers: 2  # one after the other in one process: two opponents per update
  games_per_worker: 24
  fragment_length: 100
  chunk_length: 25

system:
  device: cpu
  torch_threads: 1

run:
  max_minutes: 90
  eval_every: 40
  eval_games: 100
  eval_opponents: [chaser, naive, teamwork, init]  # init: the init_from team
  checkpoint_every: 25
  keep_checkpoints: 5
