# 11v11 in football_env with rcssserver 19's physics and pitch (football_env.server_model),
# the kick-off formation scaled onto it as the bridge places it (see 2v2_rcss).
defaults:
  - /schema/env@_here_
  - _self_

physics: rcss
pitch_length: 105.0
pitch_width: 68.0
goal_width: 14.02
