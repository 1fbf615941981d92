# No wandb run. The job log (train.log) still gets one line per iteration, and the final
# evaluation tables, checkpoint and video are written as usual.
defaults:
  - /schema/logger@_here_
  - _self_

mode: disabled
