# Full 11 vs 11 (football_env.params.EnvParams; every field is a key, e.g. env.kick_speed).
defaults:
  - /schema/env@_here_
  - _self_

team_sizes: [11, 11]
episode_length: 400
spawn: formation  # FORMATION_11 (GK, 4 DEF, 3 MID, 3 ATT); `random` scatters the players
spawn_noise: 5.5  # uniform noise on each formation spot, clipped to the own half
ball_spawn: random
shaping: true  # the curriculum switches it off for good once the team scores often
goal_reward: 1.0
ball_reward_weight: 0.1  # times the ball's velocity towards the opponents' goal
player_reward_weight: 0.05  # times the player's velocity towards the ball
