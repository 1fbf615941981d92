# Two players a side (football_env.params.EnvParams; every field is a key, e.g. env.kick_speed).
defaults:
  - /schema/env@_here_
  - _self_

team_sizes: [2, 2]
spawn: random  # players anywhere in their own half, as in the 2v2 runs meant for transfer
