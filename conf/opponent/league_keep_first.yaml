# league_laptop, but the first snapshot never leaves: with `init_from=` that is the team the
# run started from, so the learner keeps playing it (p ∝ w^ψ draws it while it still wins)
# instead of forgetting it after max_size snapshots. laptop_11v11 uses it, so that a team
# trained on at 11v11 must stay ahead of the 2v2 team it came from.
defaults:
  - league_laptop@_here_
  - _self_

keep_first: true
