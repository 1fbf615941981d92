"""Judging policies: games against teams, tournaments, and what they are reported with.

| module          | what it holds                                                          |
|-----------------|------------------------------------------------------------------------|
| `games`         | `evaluate` (a policy against one team), `play_match`, `EvalResult`     |
| `contestants`   | who plays: checkpoints, handcrafted teams, RoboCup base teams          |
| `filters`       | observation filters (an ablation: what a player is allowed to see)     |
| `tournament`    | `run_tournament`: every pair plays, both sides, seeds paired           |
| `team_metrics`  | the per-step team metrics of the paper's Table 3, reduced per game     |
| `positions`     | where each shirt stands, counted per step (the heatmaps' data)         |
| `analysis`      | tables, plots, heatmaps and the report of a finished tournament        |
| `video`         | a policy's game as a recording or a video                              |
| `curves`        | score over wall-clock hours or updates from run folders (a command)    |

`python -m mappo.evaluate` is the tournament command. Ray dispatch of a tournament's games
lives with the rest of the Ray system (`mappo.distributed.tournament`). Nothing is imported
here, so `python -m mappo.evaluation.curves` loads without torch.
"""
