# @package _global_
# Training opponents: the policy's own copies only (run.self_play_only); the bots only in evaluations.
# The paper's main experiment on a laptop's CPU: full 11 vs 11 from scratch (no init_from),
# self-play only (the bots play in the evaluations, never in training: run.self_play_only
# refuses them as training opponents), reward shaping removed by the paper's rule, three
# hours of wall clock. The opponent scheme is a config group (Figs. 4-6 of the paper):
#   python -m mappo.train -m experiment=laptop_paper_11v11 opponent=polyak,league,self_play seed=0,1,2
#   python -m mappo.train -m experiment=laptop_paper_11v11 network=feedforward seed=0,1,2
# A run stopped on the way goes on with resume=<its folder>; the budget is the run's,
# resumes included.
# Settings: laptop_paper_2v2's network and PPO at 11v11 with 48 games x 100 steps per
# update (52,800 agent-steps); a probe of these settings with shaping kept on scored 0.90
# against naive at 38 minutes.
# - Shaping: the paper's rule (off for good once the team scored in > 75 % of its last 100
#   training games), counted over the games it trains on, all against its own copies.
defaults:
  - override /env: 11v11  # spawn: formation (the kick-off spots of FORMATION_11)
  - override /network: attention
  - override /opponent: polyak  # the paper's main arm; league and self_play are the others
  - override /system: local
  - override /logger: wandb_offline

name: laptop_paper_11v11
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
  games_per_worker: 48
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
  checkpoint_every: 25
  keep_checkpoints: 5
