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

name: evaluate  # names the output folder and the wandb run
teams: [random, naive, teamwork]
games: 500  # per pairing, sides swapped for half of them (the paper plays 500)
team_size: 11  # players per side; checkpoints play at this size whatever they trained at
batch: 250  # games played at once per chunk; memory grows with it
workers: 0  # 0: play in this process; > 0: chunks as Ray tasks, this many at a time
address: null  # Ray, with workers > 0: null starts a local cluster, "auto" joins a running one
seed: 0
reference: naive  # the opponent of the team-metrics table (paper Table 3)
deterministic: false  # policies play their mean action instead of sampling
progress: true  # a progress bar with an ETA on stderr
torch_threads: 1  # the policies' inference is small: more threads only contend with other
#                   processes (with two tournaments running, a third on this 2-core machine
#                   took 2.4x as long with torch's default of 2 threads as with 1)
out: outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}  # tables, figures, .hydra/, evaluate.log

env:  # football_env.params.EnvParams without team_sizes (use team_size) and shaping
  episode_length: 400
  spawn: formation  # 11 a side; smaller teams always spawn at random in their half

simulator:  # where the games run (mappo.simulator.SimulatorConfig)
  name: football_env  # or rcss: the RoboCup server (rcssserver 19), one server per game of a
  #                     batch; there rcss_naive (the rcss naive team) may play, and the team
  #                     metrics and heatmaps come from the trainer's true state
  binary: null  # rcss: rcssserver on PATH, or a path
  vision: see  # rcss: what each player's see shows; "cone": football_env's rule on the truth
  view_width: wide  # rcss: the 180° cone of football_env; a see every 3rd cycle
  set_pieces: auto  # rcss: "auto" plays them here (evaluations have no shaping); "skip"
  kick_power: 100.0  # rcss: the kick of [move, rotate] actions when the ball is kickable
  step_timeout_s: 5.0  # rcss: how long one cycle may take before the game is given up
  action_mode: simple  # rcss: "hybrid" for policies trained with the paper's 11 action values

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
