# Past snapshots of the policy, opponent i sampled with p_i = w_i^psi / sum_j w_j^psi, w_i its
# win rate against the current policy (league.config.LeagueConfig; the paper's values).
defaults:
  - /schema/opponent_league@_here_
  - _self_

name: league
snapshot_every: 10  # a snapshot joins every this many learner iterations
psi: 2.0  # >= 0; 0 samples uniformly
window: 1000  # w_i is over each opponent's last `window` games
min_games: 100  # w_i is held at 0.5 until this many games are played
max_size: null  # most snapshots kept (the oldest leaves); null: no limit
include_latest: false  # the latest policy is a member too (self-play games)
handcrafted: []  # fixed members from football_env.teams, e.g. [random, naive]
