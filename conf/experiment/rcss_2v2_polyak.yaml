# @package _global_
# Training opponents: the policy's own copies only (the Polyak opponent); the bots only in evaluations.
# The paper's RoboCup experiment (its section 5.5: the Polyak opponent, the hybrid action
# head, 400-cycle episodes, set pieces skipped while shaping is on) on rcssserver 19 at 2v2,
# sized for a laptop's CPU: the laptop network, 8 servers per worker stepped together, an
# update every 100 cycles, 2 PPO epochs. rcssserver on PATH (or simulator.binary=).
#   python -m mappo.train experiment=rcss_2v2_polyak
# The full-size run is rcss_11v11_polyak. The football_env bots play [move, rotate] only,
# so the run is evaluated against the server's naive team (rcss_naive).
defaults:
  - override /env: rcss_2v2  # spawn: random; set_pieces: auto
  - override /network: attention
  - override /opponent: polyak  # alpha 0.01, frozen below a 0.55 mean outcome
  - override /system: local
  - override /logger: wandb_offline

name: rcss_2v2_polyak
iterations: 100000  # the wall-clock budget ends the run

simulator:
  action_mode: hybrid  # the paper's Table 1: five selectors, then powers and directions

network:
  hidden_size: 64
  embed_size: 32
  num_heads: 2
  lstm_size: 64

ppo:
  lr: 1.0e-3
  epochs: 2
  num_minibatches: 4
  entropy_coef: 0.0

curriculum:
  threshold: 1.0  # shaping (and with it the skipped set pieces) stays on, as in laptop_2v2

rollout:
  num_workers: 1
  games_per_worker: 8  # 8 servers, each running its cycle while the others are sent to
  fragment_length: 100
  chunk_length: 25

system:
  device: cpu
  torch_threads: 1

run:
  max_minutes: 60
  eval_every: 25
  eval_games: 20  # 20 servers at once, 400 cycles each
  eval_opponents: [rcss_naive]
  checkpoint_every: 25
  keep_checkpoints: 5
