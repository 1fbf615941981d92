# `python -m mappo.train`: MA-PPO on the football simulator. Compose with groups and presets:
#   python -m mappo.train experiment=smoke                  # a few minutes on a laptop
#   python -m mappo.train env=2v2 opponent=league opponent.psi=1 iterations=500
#   python -m mappo.train -m seed=0,1,2                     # a sweep, one folder per job
#   python -m mappo.train resume=outputs/smoke/<date_time>  # continue a run
# Every key is checked against mappo/config/schema.py at start: an unknown key, a wrong type or a
# value out of range stops the run with a message naming the key.
defaults:
  - schema/train@_here_
  - env: 1v1
  - network: attention
  - opponent: self_play
  - system: local
  - logger: wandb_offline
  - _self_
  - experiment: null  # a preset in conf/experiment/ overrides everything above

name: default  # names the output folder and the wandb run
out_dir: ${hydra:runtime.output_dir}  # checkpoints, eval tables, video, wandb run, log
# The other keys keep their schema's defaults; what each means, and its default:
#   seed, iterations, resume, init_from     mappo/config/schema.py (TrainSchema)
#   ppo                                     mappo/config/learning.py (PPOConfig)
#   curriculum                              mappo/algorithm/curriculum.py (CurriculumConfig)
#   rollout (workers, games, fragments)     mappo/config/spec.py (RolloutConfig)
#   run (evaluations, checkpoints, budget)  mappo/config/spec.py (RunConfig)
#   simulator                               mappo/config/simulator.py (SimulatorConfig)
# and the groups' in their files. `python -m mappo.train --cfg job [overrides]` prints the
# composed config.

hydra:
  help:
    app_name: mappo.train
    header: |
      python -m mappo.train [group=option ...] [key=value ...]: train MA-PPO on the football
      simulator. A few-minute first run: python -m mappo.train experiment=smoke
    footer: |-
      Every key is checked against mappo/config/schema.py at start (the `schema` group holds those
      schemas; pick options from the other groups). Hydra's own flags: --hydra-help
  run:  # a resumed run goes on in its own folder
    dir: ${resume_run_dir:${resume},outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}}
  output_subdir: ${resume_subdir:${resume},${hydra.runtime.output_dir},${now:%Y-%m-%d_%H-%M-%S}}
  sweep:
    dir: multirun/${name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
