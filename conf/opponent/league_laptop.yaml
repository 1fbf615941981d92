# The league of the laptop presets: the newest 20 snapshots, the latest policy (self-play
# games) and the three bots, sampled with p_i ∝ w_i^psi as in `league`, so a bot that beats
# the team is drawn often until it no longer does. Win rates count from 20 games on. The
# bots are members, not held out: the presets train to beat them (at 1v1, teamwork plays
# as naive).
defaults:
  - /schema/opponent_league@_here_
  - _self_

name: league
min_games: 20
max_size: 20  # the oldest snapshot leaves: the bots keep a share of the games
include_latest: true
handcrafted: [random, naive, teamwork]
