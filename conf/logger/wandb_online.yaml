# Stream the run to wandb.ai (run `wandb login` first, or set WANDB_API_KEY). A local
# copy is kept in <out_dir>/wandb/run-*/.
defaults:
  - /schema/logger@_here_
  - _self_

mode: online
