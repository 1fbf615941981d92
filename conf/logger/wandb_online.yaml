# Stream the run to wandb.ai (run `wandb login` first, or set WANDB_API_KEY). A local
# copy is kept in <out_dir>/wandb/run-*/.
defaults:
  - /schema/logger@_here_
  - _self_

mode: online
project: football-marl
entity: null  # your wandb user or team; null: your default entity
group: null
tags: []
table_every: 10  # iterations between league win-rate tables
video_every: 0  # iterations between match videos (policy vs naive); 0: only at the end
