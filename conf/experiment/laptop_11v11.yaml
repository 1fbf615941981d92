# @package _global_
# Full 11 vs 11 on a laptop's CPU for 3 hours of wall clock (run.max_minutes), best started
# from a laptop_2v2 team (the attention networks take any number of players, so its weights
# fit as they are; optimisers, counters and the league start fresh):
#   python -m mappo.train experiment=laptop_11v11 init_from=outputs/laptop_2v2/<date>
# The budget is the run's, resumes included (the checkpoint keeps its clock): a run stopped
# after 100 minutes and resumed with `resume=<its folder>` trains 80 more.
# The laptop_2v2 settings (see there for why) at 11 a side, with 48 games per fragment: an
# update learns from 52,800 agent-steps of 48 games (laptop_2v2: 25,600 of 128 games; at
# 1v1 and 2v2 more games per update was what decided learning per hour, issue 13). With 16
# games, its first 20 minutes (250 updates) from a 32-game laptop_2v2 team gave 0.89 against
# naive, 0.70 against teamwork and 0.43 against that 2v2 team (200 games each). From the
# 128-game, 5-epoch laptop_2v2 seed-0 team (0.963 against naive and 0.858 against teamwork
# at 11v11, 200 games), the whole 180 minutes (804 updates) made it worse, not better: 0.922
# against naive, 0.835 against teamwork and 0.263 against the team it started from (200
# games each; the paper's finding would be > 0.5, issue 13's goal 0.65). Not tried yet: 2
# epochs (as laptop_2v2 now has), a lower learning rate, a critic warmed up first.
defaults:
  - override /env: 11v11  # spawn: formation (the kick-off spots of FORMATION_11)
  - override /network: attention
  - override /opponent: league_laptop  # 20 snapshots, the latest policy, the three bots
  - override /system: local
  - override /logger: wandb_offline

name: laptop_11v11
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
  games_per_worker: 48
  fragment_length: 100
  chunk_length: 25
  device: cpu
  torch_threads: 1

run:
  max_minutes: 180
  eval_every: 25
  eval_games: 100
  checkpoint_every: 25
  keep_checkpoints: 5
