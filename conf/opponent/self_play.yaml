# The opponent is always the learner's latest policy (league.config.SelfPlayConfig).
defaults:
  - /schema/opponent_self_play@_here_
  - _self_

name: self_play
