# @package _global_
# Training opponents: the policy's own copies only (the Polyak opponent); the bots only in evaluations.
# The paper's RoboCup experiment (its section 5.5) on rcssserver 19: 11 vs 11 against a
# Polyak-averaged opponent, the hybrid action head (Table 1: 11 values), 400-cycle episodes,
# throw-ins, corners and goal kicks skipped while reward shaping is on, the paper's network
# and PPO settings, 10 rollout workers (one server per game) and a GPU learner on a Ray
# cluster, as paper_polyak. rcssserver on PATH of every node (or simulator.binary=).
#   ray start --head && python -m mappo.train experiment=rcss_11v11_polyak
# Values the paper does not give (games per worker, iterations, evaluation) are budgets.
# The football_env bots play [move, rotate] only: the run is evaluated against the server's
# naive team (rcss_naive). rcss_2v2_polyak is the laptop-sized variant.
defaults:
  - override /env: rcss_11v11  # spawn: formation; set_pieces: auto
  - override /network: attention
  - override /opponent: polyak  # alpha 0.01, frozen below a 0.55 mean outcome
  - override /system: cluster
  - override /logger: wandb_offline

name: rcss_11v11_polyak
iterations: 10000

simulator:
  action_mode: hybrid

ppo:
  clip: 0.1
  epochs: 5

run:
  eval_every: 50
  eval_games: 20
  eval_opponents: [rcss_naive]
  checkpoint_every: 50
  keep_checkpoints: 5

rollout:
  num_workers: 10
  games_per_worker: 2  # servers per worker, stepped together
  fragment_length: 400  # one full episode per fragment
