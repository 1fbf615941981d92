# league_rcss whose first snapshot, the `init_from` team, never leaves (as league_keep_first):
# the opponents of laptop_rcss_11v11, which starts from the server's 2v2 team and must stay
# ahead of it.
defaults:
  - league_rcss@_here_
  - _self_

keep_first: true
