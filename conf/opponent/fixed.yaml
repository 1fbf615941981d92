# Every game against one handcrafted team (league.config.FixedConfig).
defaults:
  - /schema/opponent_fixed@_here_
  - _self_

name: fixed
