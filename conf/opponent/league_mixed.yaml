# A league for small budgets: past snapshots, the latest policy itself (self-play games) and
# the random and naive teams as fixed members, sampled with p_i ∝ w_i^psi as in `league`;
# win rates count from 20 games on, so new members matter sooner.
defaults:
  - /schema/opponent_league@_here_
  - _self_

name: league
min_games: 20
include_latest: true
handcrafted: [random, naive]
