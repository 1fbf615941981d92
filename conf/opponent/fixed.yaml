# Every game against one handcrafted team (league.config.FixedConfig).
defaults:
  - /schema/opponent_fixed@_here_
  - _self_

name: fixed
team: random  # random, naive or teamwork (football_env.teams)
window: 1000  # games in the logged win rate of the team against the learner
