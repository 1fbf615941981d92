# A Polyak-averaged copy of the policy, frozen while the learner cannot beat it
# (league.config.PolyakConfig; the paper's alpha and threshold).
defaults:
  - /schema/opponent_polyak@_here_
  - _self_

name: polyak
