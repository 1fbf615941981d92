# A Polyak-averaged copy of the policy, frozen while the learner cannot beat it
# (league.config.PolyakConfig; the paper's alpha and threshold).
defaults:
  - /schema/opponent_polyak@_here_
  - _self_

name: polyak
alpha: 0.01  # theta_2 <- alpha * theta_1 + (1 - alpha) * theta_2 after every update; in (0, 1]
freeze_threshold: 0.55  # frozen while the learner's mean outcome against it is below this
window: 1000  # the mean is over the last `window` games
min_games: 100  # never frozen before the window holds this many games
