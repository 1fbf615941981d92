# Past snapshots of the policy, opponent i sampled with p_i = w_i^psi / sum_j w_j^psi, w_i its
# win rate against the current policy (league.config.LeagueConfig; the paper's values).
defaults:
  - /schema/opponent_league@_here_
  - _self_

name: league
