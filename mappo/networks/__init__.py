"""Policy and critic networks of MA-PPO (paper Fig. 2).

- `Policy`: egocentric observation → entity encoder → `out_ff` → 2-layer LSTM → tanh-squashed
  Gaussian over `[move, rotate]`; `act`, `evaluate_actions`, `initial_state`.
- `Critic`: a team's global state → one value per player, `[..., N_team]`.
- `NetworkConfig` (in `mappo.config.learning`) picks sizes, the activation and the encoder
  ("attention" or the "feedforward" pooling ablation).
"""

from mappo.config.learning import NetworkConfig
from mappo.networks.critic import Critic
from mappo.networks.policy import (
    ACTION_SIZE,
    NUM_LSTM_LAYERS,
    LSTMState,
    Policy,
    starts_from_dones,
)
from mappo.networks.tensors import merge_leading, to_torch

__all__ = [
    "ACTION_SIZE",
    "NUM_LSTM_LAYERS",
    "Critic",
    "LSTMState",
    "NetworkConfig",
    "Policy",
    "merge_leading",
    "starts_from_dones",
    "to_torch",
]
