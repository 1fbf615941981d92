# Policy and critic of the paper's Fig. 2 (mappo.config.NetworkConfig): entity embeddings,
# multi-head attention from the player's own encoding over teammates and opponents.
defaults:
  - /schema/network@_here_
  - _self_

encoder: attention
hidden_size: 128  # width of every 2-layer MLP block
embed_size: 64  # entity embeddings and attention; a multiple of num_heads
num_heads: 4
lstm_size: 128  # the policy's two LSTM layers
activation: relu
log_std_init: 0.0
entropy: gaussian  # or `sample`: -log pi of one squashed sample
