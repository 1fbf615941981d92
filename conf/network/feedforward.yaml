# The ablation of the attention (mappo.config.NetworkConfig): masked mean and max pooling
# of the entity embeddings into an MLP instead of attention; the other blocks are the same.
defaults:
  - /schema/network@_here_
  - _self_

encoder: feedforward
hidden_size: 128  # width of every 2-layer MLP block
embed_size: 64  # entity embeddings and attention; a multiple of num_heads
num_heads: 4  # unused by the pooling encoder
lstm_size: 128  # the policy's two LSTM layers
activation: relu
log_std_init: 0.0
entropy: gaussian  # or `sample`: -log pi of one squashed sample
