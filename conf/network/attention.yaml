# Policy and critic of the paper's Fig. 2 (mappo.config.learning.NetworkConfig): entity embeddings,
# multi-head attention from the player's own encoding over teammates and opponents.
defaults:
  - /schema/network@_here_
  - _self_

