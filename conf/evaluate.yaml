# `python -m mappo.evaluate`: a round-robin tournament of handcrafted teams and checkpoints,
# with the paper's tables and figures (outcome matrix, wins/draws/losses, team metrics,
# position heatmaps):
#   python -m mappo.evaluate teams=[random,naive,teamwork] games=500 team_size=11 out=DIR
#   python -m mappo.evaluate teams=[naive,teamwork,league:outputs/run,l3:outputs/run@nearest3]
#   python -m mappo.evaluate team_size=2 games=100 env.spawn=random logger=wandb_offline
#   python -m mappo.evaluate simulator.name=rcss team_size=2 games=4 batch=2 \
#       teams=[rcss_naive,mine:outputs/run] out=DIR     # on the RoboCup server
# A team is `[label=]source[@nearestK]`: a handcrafted team (random, naive, teamwork; on the
# server also rcss_naive) or a checkpoint file or folder; `label:source` is the same and needs
# no quotes in a list here.
# Every key is checked against mappo/evaluate.py (EvaluateSchema) at start.
defaults:
  - schema/evaluate@_here_
  - logger: disabled  # logger=wandb_offline records the tables and figures as a wandb run
  - _self_

out: outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}  # tables, figures, .hydra/, evaluate.log
# The other keys keep their schema's defaults; what each means, and its default:
#   teams, games, team_size, batch, workers, address, seed, reference, deterministic,
#   progress, torch_threads                 mappo/evaluate.py (EvaluateSchema)
#   env (without team_sizes and shaping)    football_env/params.py (EnvParams); env.physics
#                                           and env.kick_aim: the policies' own unless given
#   simulator (football_env or rcss)        mappo/config/simulator.py (SimulatorConfig)
# `python -m mappo.evaluate --cfg job [overrides]` prints the composed config.

hydra:
  help:
    app_name: mappo.evaluate
    header: |
      python -m mappo.evaluate [key=value ...]: a round-robin tournament of handcrafted teams
      and checkpoints, with the outcome matrix, W/D/L, team metrics and position heatmaps.
    footer: |-
      Of the groups above only `logger` applies here (the others configure training). Every
      key is checked against mappo/evaluate.py at start. Hydra's own flags: --hydra-help
  run:
    dir: ${out}
  sweep:
    dir: ${out}
    subdir: ${hydra.job.num}
  job:
    chdir: false
