# Record the run with wandb offline: no account, no network. The run lands in
# <out_dir>/wandb/offline-run-*/; upload it later with `wandb sync <that folder>`.
defaults:
  - /schema/logger@_here_
  - _self_

