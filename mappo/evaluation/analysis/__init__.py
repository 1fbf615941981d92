"""Analysis of tournament games: what teams do (`team_metrics`), where their players stand
(`heatmaps`), and the paper's tables (`tables`) and figures (`plots`).

Statistics are accumulated while the games run (`mappo.evaluation.tournament`), with cheap numpy
reductions over the `[B, N]` arrays of each step; no trajectory is stored.
"""
