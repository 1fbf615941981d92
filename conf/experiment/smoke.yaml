# @package _global_
# Training opponents: the handcrafted bots (the random team, opponent=fixed).
# A few minutes on 2 CPU cores: 1 vs 1 against the random team with a small network, on an
# embedded Ray cluster (2 rollout worker actors, a learner actor, a league actor); 30
# updates of 2 x 16 games x 100 steps (the untrained policy scores about 0.5 against random;
# collection is asynchronous, so runs differ with the machine's load), then the final
# evaluation against random, naive and teamwork (eval.md, eval.csv), a checkpoint and
# match.mp4 of the policy against naive. `system=local` runs the same in one process.
#   python -m mappo.train experiment=smoke
defaults:
  - override /env: 1v1
  - override /network: attention
  - override /opponent: fixed  # team: random
  - override /system: ray_local
  - override /logger: wandb_offline

name: smoke
iterations: 30

network:
  hidden_size: 64
  embed_size: 32
  num_heads: 2
  lstm_size: 64

ppo:
  lr: 1.0e-3
  num_minibatches: 8
  entropy_coef: 0.0

rollout:
  num_workers: 2
  games_per_worker: 16
  fragment_length: 100  # a quarter episode per update; episodes go on across updates
  chunk_length: 25

system:
  device: cpu
  torch_threads: 1  # small networks run fastest on one thread

run:
  eval_every: 10
  eval_games: 50
  checkpoint_every: 10
