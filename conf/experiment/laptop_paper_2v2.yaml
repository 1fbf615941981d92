# @package _global_
# Training opponents: the policy's own copies only (run.self_play_only); the bots only in evaluations.
# The paper's method at 2 vs 2 on a laptop's CPU: from scratch, self-play only (the bots
# play in the evaluations, never in training: run.self_play_only refuses them as training
# opponents), reward shaping removed by the paper's rule. The opponent scheme is a config
# group; the paper's three arms and its feed-forward ablation:
#   python -m mappo.train -m experiment=laptop_paper_2v2 opponent=polyak,league,self_play seed=0,1,2
#   python -m mappo.train -m experiment=laptop_paper_2v2 network=feedforward seed=0,1,2
# Players spawn anywhere in their half (as the paper's 2v2 teams did), so the team also
# plays from 11v11 kick-off spots: Table 2 sets it against the laptop_paper_11v11 team of
# equal wall clock at 11v11.
# Settings: laptop_2v2's (a small attention network, 128 games x 100 steps per update, 2 PPO
# epochs, lr 1e-3, one process, one torch thread), without its bots and its shaping kept on.
# - Shaping: the paper's rule (off for good once the team scored in > 75 % of its last 100
#   training games). Every training game is against the policy's own copies here, so the
#   rule counts exactly the games it trains on (in laptop_2v2 the random bot in the league
#   switched shaping off before update 50).
defaults:
  - override /env: 2v2  # spawn: random
  - override /network: attention
  - override /opponent: polyak  # the paper's main arm; league and self_play are the others
  - override /system: local
  - override /logger: wandb_offline

name: laptop_paper_2v2
iterations: 100000  # the wall-clock budget ends the run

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
  threshold: 0.75  # the paper's rule
  window: 100
  count: all  # every training game is against a policy

rollout:
  num_workers: 1
  games_per_worker: 128
  fragment_length: 100
  chunk_length: 25

system:
  device: cpu
  torch_threads: 1

run:
  self_play_only: true  # a handcrafted training opponent is a config error
  max_minutes: 180
  eval_every: 50
  eval_games: 100
  eval_opponents: [naive, teamwork]
  checkpoint_every: 50
  keep_checkpoints: 5
