# The ablation of the attention (mappo.config.learning.NetworkConfig): masked mean and max pooling
# of the entity embeddings into an MLP instead of attention; the other blocks are the same.
defaults:
  - /schema/network@_here_
  - _self_

encoder: feedforward
