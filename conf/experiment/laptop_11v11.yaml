# @package _global_
# Training opponents: the handcrafted bots as well as snapshots and the start team (league_keep_first).
# Full 11 vs 11 on a laptop's CPU for 3 hours of wall clock (run.max_minutes), best started
# from a laptop_2v2 team (the attention networks take any number of players, so its weights
# fit as they are; optimisers, counters and the league start fresh):
#   python -m mappo.train experiment=laptop_11v11 init_from=outputs/laptop_2v2/<date>
# The budget is the run's, resumes included (the checkpoint keeps its clock): a run stopped
# after 100 minutes and resumed with `resume=<its folder>` trains 80 more.
# Why these settings (issue 13, measured on 2 cores):
# - 48 games x 100 steps per update (52,800 agent-steps): at 1v1 and 2v2 more games per
#   update was what decided learning per hour.
# - The first try, laptop_2v2's settings as they were (5 epochs, lr 1e-3, both shaping
#   terms, the team it started from leaving the league after 200 updates), made its 2v2
#   team worse in 180 minutes (804 updates): 0.922 against naive, 0.835 against teamwork,
#   0.263 against the team it started from (200 games each; from 0.963 and 0.858). Hence:
#   - the team it started from stays in the league (league_keep_first), and is evaluated
#     against (`init` in run.eval_opponents: the init_from team);
#   - no reward for running at the ball (env.player_reward_weight=0): paid to all eleven
#     players, it pays the swarm that 2v2 play taught; the ball term (towards the
#     opponents' goal) stays on, shared by the team;
#   - 2 PPO epochs (as laptop_2v2) and half its learning rate, for a network that already
#     plays.
#   With these, 100 minutes (1,174 and 1,264 updates) from two 22-minute laptop_2v2 teams
#   gave teams that beat both 2v2 teams at 11v11, but by less than the goal: 0.573 and
#   0.542 against the team each started from, 0.595 and 0.590 against the other (200
#   games each; the goal is 0.65); the score against the start reached ~0.6 within 20
#   minutes and stayed there.
# - Hence the learning rate falls linearly to a tenth over the budget (ppo.lr_schedule),
#   and two workers of 24 games each (stepped one after the other) play two league
#   opponents per update instead of one. With these, 100 minutes (667 and 684 updates on a
#   slower machine) from two 30-minute laptop_2v2 teams: 0.695 and 0.665 against the team
#   each started from, 0.700 and 0.725 against the other (the best 2v2 team: 0.700 and
#   0.665), 0.993 and 1.000 against naive, 0.998 and 0.995 against teamwork (200 games
#   each; README, Learning). The score against the start rose while the rate fell (0.50-0.57
#   in the first hour, 0.62-0.69 in the last 40 minutes); the two changes are not ablated.
defaults:
  - override /env: 11v11  # spawn: formation (the kick-off spots of FORMATION_11)
  - override /network: attention
  - override /opponent: league_keep_first  # league_laptop, the starting team kept
  - override /system: local
  - override /logger: wandb_offline

name: laptop_11v11
iterations: 100000  # the wall-clock budget ends the run

network:
  hidden_size: 64
  embed_size: 32
  num_heads: 2
  lstm_size: 64

env:
  player_reward_weight: 0.0

ppo:
  lr: 5.0e-4
  lr_schedule: linear  # to lr_end_factor x lr when run.max_minutes is spent
  lr_end_factor: 0.1
  epochs: 2
  num_minibatches: 8
  entropy_coef: 0.0

curriculum:
  threshold: 1.0  # shaping stays on for the whole run (see laptop_2v2)

rollout:
  num_workers: 2  # one after the other in one process: two opponents per update
  games_per_worker: 24
  fragment_length: 100
  chunk_length: 25

system:
  device: cpu
  torch_threads: 1

run:
  max_minutes: 180
  eval_every: 40
  eval_games: 100
  eval_opponents: [naive, teamwork, init]  # init: the init_from team, when there is one
  checkpoint_every: 25
  keep_checkpoints: 5
