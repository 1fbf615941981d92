"""Configuration dataclasses of the MA-PPO core: network sizes and PPO hyper-parameters.

Plain frozen dataclasses without torch imports, so that Hydra structured-config schemas in
`conf/` can mirror them and validation happens once, here.

Defaults: the paper (Smit et al., 2023) gives the PPO clip (0.1) and the number of epochs (5);
every other PPO value is MAPPO's default (Yu et al., 2022, `onpolicy/config.py`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Activation = Literal["relu", "silu"]
EncoderKind = Literal["attention", "feedforward"]
EntropyEstimate = Literal["gaussian", "sample"]
LRSchedule = Literal["constant", "linear"]

ACTIVATIONS: tuple[Activation, ...] = ("relu", "silu")
ENCODERS: tuple[EncoderKind, ...] = ("attention", "feedforward")
ENTROPY_ESTIMATES: tuple[EntropyEstimate, ...] = ("gaussian", "sample")
LR_SCHEDULES: tuple[LRSchedule, ...] = ("constant", "linear")


@dataclass(frozen=True)
class NetworkConfig:
    """Sizes and variants of the policy and critic (paper Fig. 2).

    - `hidden_size`: width of every 2-layer MLP block (`value_ff`, `out_ff` and the hidden layer
      of the entity and encode blocks).
    - `embed_size`: size of the entity embeddings and of the attention (queries, keys, values);
      a multiple of `num_heads`.
    - `lstm_size`: hidden size of the policy's two LSTM layers.
    - `encoder`: "attention" (multi-head attention from the encode embedding over the entity
      embeddings) or "feedforward" (masked mean and max pooling of the entity embeddings into
      an MLP; the paper's ablation).
    - `activation`: "relu" or "silu", used after both layers of every block.
    - `log_std_init`: initial value of the policy's state-independent log standard deviation
      of the pre-tanh Gaussian.
    - `action_size`: values per player's action: 2, `[move, rotate]` (football_env, and the
      RoboCup server's `simple` mode); 11 for the server's `hybrid` mode (the paper's Table
      1). Set from `simulator.action_mode` by the trainer, not a config key.
    - `entropy`: "gaussian" returns the closed-form entropy of the pre-tanh Gaussian (an upper
      bound of the squashed entropy); "sample" returns -log π(ã) of one reparameterised sample
      ã per step (an unbiased estimate of the squashed entropy).
    """

    hidden_size: int = 128
    embed_size: int = 64
    num_heads: int = 4
    lstm_size: int = 128
    encoder: EncoderKind = "attention"
    activation: Activation = "relu"
    log_std_init: float = 0.0
    entropy: EntropyEstimate = "gaussian"
    action_size: int = 2

    def __post_init__(self) -> None:
        for name in ("hidden_size", "embed_size", "num_heads", "lstm_size", "action_size"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"NetworkConfig.{name} must be a positive int, got {value!r}")
        if self.embed_size % self.num_heads != 0:
            raise ValueError(
                f"NetworkConfig.embed_size ({self.embed_size}) must be a multiple of "
                f"num_heads ({self.num_heads})"
            )
        if self.encoder not in ENCODERS:
            raise ValueError(
                f"NetworkConfig.encoder must be one of {ENCODERS}, got {self.encoder!r}"
            )
        if self.activation not in ACTIVATIONS:
            raise ValueError(
                f"NetworkConfig.activation must be one of {ACTIVATIONS}, got {self.activation!r}"
            )
        if self.entropy not in ENTROPY_ESTIMATES:
            raise ValueError(
                f"NetworkConfig.entropy must be one of {ENTROPY_ESTIMATES}, got {self.entropy!r}"
            )


@dataclass(frozen=True)
class PPOConfig:
    """Hyper-parameters of the MA-PPO update.

    - `clip`, `epochs`: the paper's values (0.1, 5).
    - `gamma`, `gae_lambda`: discount and GAE λ.
    - `lr`, `adam_eps`: Adam step size and epsilon (for policy and critic alike).
    - `lr_schedule`, `lr_end_factor`: "constant" keeps `lr`; "linear" lowers it in a straight
      line from `lr` at the start of the run to `lr * lr_end_factor` when the run is spent:
      by updates (`iterations`) or by its wall-clock budget (`run.max_minutes`), whichever is
      further on (`lr_at`).
    - `entropy_coef`, `value_coef`: weights of the entropy bonus and the value loss.
    - `max_grad_norm`: global gradient-norm clip per network.
    - `value_clip`: half-width of MAPPO's clipped value loss in normalised-value units (MAPPO
      uses the policy clip); None disables value clipping.
    - `huber_delta`: Huber loss threshold of the value loss; None uses the squared error.
    - `normalize_advantages`: standardise advantages over each minibatch.
    - `value_norm`: normalise returns with a `ValueNormalizer` (the critic predicts
      normalised values).
    - `num_minibatches`: minibatches per epoch.
    """

    clip: float = 0.1
    epochs: int = 5
    gamma: float = 0.99
    gae_lambda: float = 0.95
    lr: float = 5e-4
    lr_schedule: LRSchedule = "constant"
    lr_end_factor: float = 0.0
    adam_eps: float = 1e-5
    entropy_coef: float = 0.01
    value_coef: float = 1.0
    max_grad_norm: float = 10.0
    value_clip: float | None = 0.1
    huber_delta: float | None = 10.0
    normalize_advantages: bool = True
    value_norm: bool = True
    num_minibatches: int = 1

    def __post_init__(self) -> None:
        if not self.clip > 0:
            raise ValueError(f"PPOConfig.clip must be > 0, got {self.clip}")
        for name in ("gamma", "gae_lambda"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"PPOConfig.{name} must be in [0, 1], got {value}")
        for name in ("epochs", "num_minibatches"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"PPOConfig.{name} must be a positive int, got {value!r}")
        for name in ("lr", "adam_eps", "max_grad_norm"):
            value = getattr(self, name)
            if not value > 0:
                raise ValueError(f"PPOConfig.{name} must be > 0, got {value}")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(
                f"PPOConfig.lr_schedule must be one of {LR_SCHEDULES}, got {self.lr_schedule!r}"
            )
        if not 0.0 <= self.lr_end_factor <= 1.0:
            raise ValueError(f"PPOConfig.lr_end_factor must be in [0, 1], got {self.lr_end_factor}")
        for name in ("entropy_coef", "value_coef"):
            value = getattr(self, name)
            if value < 0:
                raise ValueError(f"PPOConfig.{name} must be >= 0, got {value}")
        for name in ("value_clip", "huber_delta"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise ValueError(f"PPOConfig.{name} must be > 0 or None, got {value}")

    def lr_at(self, progress: float) -> float:
        """The step size when a fraction `progress` of the run is spent (clamped to [0, 1]).

        PPOConfig(lr=1e-3, lr_schedule="linear", lr_end_factor=0.1).lr_at(0.5)  # 5.5e-4
        """
        if self.lr_schedule == "constant":
            return self.lr
        spent = min(max(progress, 0.0), 1.0)
        return self.lr * (1.0 - spent * (1.0 - self.lr_end_factor))
