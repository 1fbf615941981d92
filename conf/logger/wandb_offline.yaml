# Record the run with wandb offline: no account, no network. The run lands in
# <out_dir>/wandb/offline-run-*/; upload it later with `wandb sync <that folder>`.
defaults:
  - /schema/logger@_here_
  - _self_

mode: offline
project: football-marl
entity: null
group: null
tags: []
table_every: 10  # iterations between league win-rate tables
video_every: 0  # iterations between match videos (policy vs naive); 0: only at the end
