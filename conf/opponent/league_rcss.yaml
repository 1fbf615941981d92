# league_laptop with the chaser bot (the server's rcss_naive rule) among the handcrafted
# teams: the opponents of laptop_rcss_2v2, whose result is counted on the server.
defaults:
  - league_laptop@_here_
  - _self_

handcrafted: [random, naive, teamwork, chaser]
