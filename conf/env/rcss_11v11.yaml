# @package _global_
# 11v11 on the official RoboCup 2D server (rcssserver 19 on PATH, or simulator.binary): one
# server per game, football_env's observations and [move, rotate] actions through
# rcss_bridge (RcssEnvConfig, action_mode "simple"), so the same trainer, policies and bots
# play there. Episodes are 400 server cycles; the server's physics replace football_env's.
# `simulator.action_mode=hybrid` plays the paper's 11 action values (Table 1), with
# opponent.handcrafted=[] (the bots play [move, rotate]).
#   python -m mappo.train env=rcss_11v11 rollout.games_per_worker=1
defaults:
  - /schema/env@env
  - _self_

simulator:
  name: rcss  # every other simulator key: mappo/config/simulator.py (SimulatorConfig); episodes of
  #            400 server cycles; set pieces skipped while shaping is on, played after
