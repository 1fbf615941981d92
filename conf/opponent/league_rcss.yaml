# league_laptop with the chaser bot (the server's rcss_naive rule) among the handcrafted
# teams: the opponents of laptop_rcss_2v2 (and, keeping its first snapshot, of
# laptop_rcss_11v11), whose results are counted on the server.
defaults:
  - league_laptop@_here_
  - _self_

handcrafted: [random, naive, teamwork, chaser]
