# `python -m mappo.train`: MA-PPO on the football simulator. Compose with groups and presets:
#   python -m mappo.train experiment=smoke                  # a few minutes on a laptop
#   python -m mappo.train env=2v2 opponent=league opponent.psi=1 iterations=500
#   python -m mappo.train -m seed=0,1,2                     # a sweep, one folder per job
#   python -m mappo.train resume=outputs/smoke/<date_time>  # continue a run
# Every key is checked against mappo/schema.py at start: an unknown key, a wrong type or a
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
seed: 0
iterations: 100  # learner updates; a resumed run continues up to this number
resume: null  # a checkpoint file, a checkpoints/ folder or an earlier run's output folder:
              # the run goes on in that folder (hydra.run.dir=<other> for a new one);
              # auto: this job's own folder's newest checkpoint, if any (a sweep in parts)
init_from: null  # the same kinds of source: start the policy and critic from its weights
                 # (optimisers, counters, league fresh), e.g. a 2v2 team trained on at 11v11
out_dir: ${hydra:runtime.output_dir}  # checkpoints, eval tables, video, wandb run, log

ppo:  # mappo.config.PPOConfig: clip and epochs from the paper, the rest MAPPO's defaults
  clip: 0.1
  epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  lr: 5.0e-4
  adam_eps: 1.0e-5
  entropy_coef: 0.01
  value_coef: 1.0
  max_grad_norm: 10.0
  value_clip: 0.1  # null: no value clipping
  huber_delta: 10.0  # null: squared error
  normalize_advantages: true
  value_norm: true
  num_minibatches: 1

curriculum:  # reward shaping stays on until the team scores in > threshold of `window` games
  enabled: true
  threshold: 0.75  # 1.0: shaping stays on for the whole run
  window: 100
  count: all  # which games fill the window: all, or `policies` (not the handcrafted teams)

run:  # mappo.spec.RunConfig (the worker counts and lengths are in `system`)
  both_sides: false  # self-play: learn from both teams' experience
  eval_every: 10  # iterations between evaluations against eval_opponents; 0: never
  eval_games: 50  # per opponent, here and in the final evaluation
  eval_opponents: [random, naive, teamwork]  # bots, checkpoints (label:path, as in a
                                             # tournament) and `init`: the init_from team
  checkpoint_every: 10  # iterations; the final iteration is always checkpointed
  keep_checkpoints: 3
  max_minutes: null  # a wall-clock budget: stop after this many minutes of training, then
                     # checkpoint and evaluate as after the last iteration; null: no budget

hydra:
  help:
    app_name: mappo.train
    header: |
      python -m mappo.train [group=option ...] [key=value ...]: train MA-PPO on the football
      simulator. A few-minute first run: python -m mappo.train experiment=smoke
    footer: |-
      Every key is checked against mappo/schema.py at start (the `schema` group holds those
      schemas; pick options from the other groups). Hydra's own flags: --hydra-help
  run:  # a resumed run goes on in its own folder
    dir: ${resume_run_dir:${resume},outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}}
  output_subdir: ${resume_subdir:${resume},${hydra.runtime.output_dir},${now:%Y-%m-%d_%H-%M-%S}}
  sweep:
    dir: multirun/${name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
