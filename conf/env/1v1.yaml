# One player a side (football_env.params.EnvParams; every field is a key, e.g. env.kick_speed).
defaults:
  - /schema/env@_here_
  - _self_

team_sizes: [1, 1]
episode_length: 400
spawn: random  # anywhere in the own half (formations exist for 11 a side only)
ball_spawn: random
shaping: true  # the curriculum switches it off for good once the team scores often
goal_reward: 1.0
ball_reward_weight: 0.1  # times the ball's velocity towards the opponents' goal
player_reward_weight: 0.05  # times the player's velocity towards the ball
