# Two players a side (football_env.params.EnvParams; every field is a key, e.g. env.kick_speed).
defaults:
  - /schema/env@_here_
  - _self_

team_sizes: [2, 2]
episode_length: 400
spawn: random  # players anywhere in their own half, as in the 2v2 runs meant for transfer
ball_spawn: random
shaping: true  # the curriculum switches it off for good once the team scores often
goal_reward: 1.0
ball_reward_weight: 0.1  # times the ball's velocity towards the opponents' goal
player_reward_weight: 0.05  # times the player's velocity towards the ball
