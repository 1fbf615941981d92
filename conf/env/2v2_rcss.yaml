# 2v2 in football_env with rcssserver 19's physics and pitch (football_env.server_model): the
# server's players, ball, kicks, turns, collisions and stamina on its 105 x 68 m pitch, and
# `[move, rotate]` played as the bridge's `simple` commands, so a team trained here meets the
# same rules on the server (simulator.name=rcss). Observations are in the bridge's units.
defaults:
  - /schema/env@_here_
  - _self_

team_sizes: [2, 2]
spawn: random  # as env=rcss_2v2 on the server
physics: rcss
pitch_length: 105.0
pitch_width: 68.0
goal_width: 14.02
