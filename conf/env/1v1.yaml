# One player a side (football_env.params.EnvParams; every field is a key, e.g. env.kick_speed).
defaults:
  - /schema/env@_here_
  - _self_

team_sizes: [1, 1]
spawn: random  # anywhere in the own half (formations exist for 11 a side only)
