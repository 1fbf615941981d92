# @package _global_
# 11v11 on the official RoboCup 2D server (rcssserver 19 on PATH, or simulator.binary): one
# server per game, football_env's observations and [move, rotate] actions through
# rcss_bridge (RcssEnvConfig, action_mode "simple"), so the same trainer, policies and bots
# play there. Episodes are 400 server cycles; the server's physics replace football_env's.
#   python -m mappo.train env=rcss_11v11 system.games_per_worker=1
defaults:
  - /schema/env@env
  - _self_

env:
  team_sizes: [11, 11]
  episode_length: 400  # server cycles
  spawn: formation
  ball_spawn: random
  shaping: true  # while on, set pieces are skipped (simulator.set_pieces: auto)
  goal_reward: 1.0
  ball_reward_weight: 0.1
  player_reward_weight: 0.05

simulator:
  name: rcss
  binary: null  # rcssserver on PATH
  vision: see  # what each player's see shows; "cone": football_env's rule on the true state
  view_width: wide  # the 180° cone of football_env; a see every 3rd cycle
  set_pieces: auto  # skipped while shaping is on, played after; "skip"; "play"
  kick_power: 100.0
  step_timeout_s: 5.0
  eval_servers: 10  # games an evaluation plays at once (one server each); more at once
  #                  starve each other's clients on a small machine and their servers exit
  action_mode: simple  # [move, rotate] as in football_env; "hybrid": the paper's 11 values
  #                     (Table 1), with opponent.handcrafted=[] (the bots play [move, rotate])
