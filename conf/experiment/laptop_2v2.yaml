# @package _global_
# Training opponents: the handcrafted bots as well as snapshots and the latest policy (league_laptop).
# 2 vs 2 on a laptop's CPU for one hour of wall clock (run.max_minutes), evaluations
# included. Players spawn anywhere in their half, so the policy also plays from 11v11
# kick-off spots (transfer: evaluate it at team_size=11, or start laptop_11v11 from it).
#   python -m mappo.train experiment=laptop_2v2
# Why these settings (issue 13, measured on 2 cores):
# - Shaping stays on for the whole run. With the paper's rule (off once the team scores in
#   > 75 % of 100 games) the random team in the pool switched it off before update 50 and
#   the run then learned from goals alone: 0.18 against naive after 1,000 updates, where the
#   same run with shaping kept on scored 0.80 (and 0.73 against teamwork).
# - The league: its own snapshots (the newest 20), the latest policy, and the three bots;
#   p ∝ w^ψ draws whoever beats the team most often, so teamwork is trained against while it
#   wins. The bots are thus not held out: these presets train to beat them.
# - 128 games x 100 steps per update (25,600 agent-steps), as at 1v1: with 32 games the two
#   seeds reached 0.73 and 0.52 against naive in the hour (200-game tournaments); with 128
#   games both seeds reached >= 0.9 against naive and >= 0.8 against teamwork (in-training
#   evaluation) after 23.0 and 17.5 minutes; after the hour, in 200-game tournaments, 0.943
#   and 0.973 against naive, 0.900 and 0.980 against teamwork (seed 0 with league_mixed: 0.968
#   and 0.955). An iteration takes 4.6 s instead of 2.0 s, but learns from four times the
#   games. README, Learning.
# - 2 PPO epochs over each batch (the paper: 5). The learner was ~80 % of the wall time; with
#   2 epochs an update takes 1.65 s instead of 3.5 s (median learned agent-steps/s 15.5k
#   against 7.3k) and learns as much per update or more: the two seeds reached >= 0.9
#   against naive and >= 0.8 against teamwork after 10.8 and 11.5 minutes (5 epochs: 23.0
#   and 17.5), and 0.99 against naive, 0.95 against teamwork after 35 minutes.
# - A small attention network, one process, one torch thread.
defaults:
  - override /env: 2v2  # spawn: random
  - override /network: attention
  - override /opponent: league_laptop  # 20 snapshots, the latest policy, the three bots
  - override /system: local
  - override /logger: wandb_offline

name: laptop_2v2
iterations: 100000  # the wall-clock budget ends the run

network:
  hidden_size: 64
  embed_size: 32
  num_heads: 2
  lstm_size: 64

ppo:
  lr: 1.0e-3
  epochs: 2  # the paper's 5 learned no more per update here, at 2.1x the learner's time
  num_minibatches: 8
  entropy_coef: 0.0

curriculum:
  threshold: 1.0  # shaping stays on for the whole run (no window can score in > 100 %)

rollout:
  num_workers: 1
  games_per_worker: 128
  fragment_length: 100
  chunk_length: 25

system:
  device: cpu
  torch_threads: 1

run:
  max_minutes: 60
  eval_every: 50
  eval_games: 100
  checkpoint_every: 50
  keep_checkpoints: 5
