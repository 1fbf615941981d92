"""The MA-PPO objective as small pure functions of torch tensors, plus the value normaliser.

Shapes: `[T, N]` is time × any flat batch of players (games × players, merged or not: every
function here broadcasts over trailing axes). Conventions:

- `dones[t] = 1` when the episode ended at step t: no bootstrapping from step t + 1. Football
  episodes end on a fixed step count, and the critic sees the remaining time, so that end is a
  true terminal of the (time-aware) MDP.
- `truncated[t] = 1` (with `dones[t]`) when the episode was cut short at step t (a server
  fault): not a real end, but its next state is gone (the game restarted), so step t gets no
  advantage at all and nothing flows across it, as Brax's PPO masks truncated steps; the step
  before still bootstraps from V(s_t).
- With value normalisation the critic predicts normalised values; `gae` takes denormalised
  values and returns raw returns, which `ValueNormalizer.normalize` maps to critic targets.

Hyper-parameter defaults live in `mappo.config.learning.PPOConfig`.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from mappo.config.learning import PPOConfig


def gae(
    *,
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    last_value: torch.Tensor,
    truncated: torch.Tensor | None = None,
    gamma: float = PPOConfig.gamma,
    lam: float = PPOConfig.gae_lambda,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalised advantage estimates and λ-returns.

    rewards, values, dones  # [T, N]  (dones 1 where the episode ended at step t)
    truncated               # [T, N]  1 where that end cut the episode short; None: never
    last_value              # [N]     V(s_T), the value after the last step
    returns                 # (advantages [T, N], returns [T, N] = advantages + values)

        δ_t = (1 − c_t)·(r_t + γ·(1 − d_t)·V_{t+1} − V_t),   A_t = δ_t + γ·λ·(1 − d_t)·A_{t+1}
    """
    not_done = 1.0 - dones.to(values.dtype)  # [T, N]
    next_values = torch.cat([values[1:], last_value.unsqueeze(0)], dim=0)  # [T, N]
    deltas = rewards + gamma * not_done * next_values - values  # [T, N]
    if truncated is not None:
        deltas = deltas * (1.0 - truncated.to(values.dtype))
    advantages = torch.empty_like(values)
    running = torch.zeros_like(last_value)  # [N]
    for t in range(values.shape[0] - 1, -1, -1):
        running = deltas[t] + gamma * lam * not_done[t] * running
        advantages[t] = running
    return advantages, advantages + values


def normalize_advantages(*, advantages: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """(A − mean A) / (std A + eps) over all elements; same shape as `advantages`."""
    return (advantages - advantages.mean()) / (advantages.std(unbiased=False) + eps)


@dataclass(frozen=True)
class PolicyLossInfo:
    """Diagnostics of one `ppo_clip_loss` call (detached scalar tensors).

    - `approx_kl`: mean of (r − 1) − log r, an unbiased estimate of KL(π_old ‖ π) ≥ 0.
    - `clip_fraction`: fraction of samples with |r − 1| > clip.
    """

    approx_kl: torch.Tensor
    clip_fraction: torch.Tensor


def ppo_clip_loss(
    *,
    log_probs: torch.Tensor,
    old_log_probs: torch.Tensor,
    advantages: torch.Tensor,
    clip: float = PPOConfig.clip,
) -> tuple[torch.Tensor, PolicyLossInfo]:
    """The clipped surrogate, to be minimised: −mean(min(r·A, clip(r, 1 ± clip)·A)).

    log_probs, old_log_probs, advantages  # [...] (same shape), r = exp(log_probs − old)
    returns                               # (scalar loss, PolicyLossInfo)
    """
    log_ratio = log_probs - old_log_probs
    ratio = torch.exp(log_ratio)
    unclipped = ratio * advantages
    clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * advantages
    loss = -torch.minimum(unclipped, clipped).mean()
    with torch.no_grad():
        info = PolicyLossInfo(
            approx_kl=((ratio - 1.0) - log_ratio).mean(),
            clip_fraction=((ratio - 1.0).abs() > clip).to(ratio.dtype).mean(),
        )
    return loss, info


def _error_loss(error: torch.Tensor, huber_delta: float | None) -> torch.Tensor:
    """Elementwise ½·e² or the Huber loss with threshold `huber_delta`."""
    if huber_delta is None:
        return 0.5 * error * error
    return F.huber_loss(error, torch.zeros_like(error), reduction="none", delta=huber_delta)


def value_loss(
    *,
    values: torch.Tensor,
    old_values: torch.Tensor,
    returns: torch.Tensor,
    clip: float | None = PPOConfig.value_clip,
    huber_delta: float | None = PPOConfig.huber_delta,
) -> torch.Tensor:
    """MAPPO's (optionally clipped) value loss, a scalar.

    values, old_values, returns  # [...] (same shape; normalised units with value norm)

    Unclipped: mean(ℓ(R − V)). Clipped: V_c = V_old + clamp(V − V_old, ±clip) and
    mean(max(ℓ(R − V), ℓ(R − V_c))). ℓ is ½·e², or Huber(e) with `huber_delta`.
    """
    loss = _error_loss(returns - values, huber_delta)
    if clip is not None:
        clipped = old_values + (values - old_values).clamp(-clip, clip)
        loss = torch.maximum(loss, _error_loss(returns - clipped, huber_delta))
    return loss.mean()


def explained_variance(*, y_pred: torch.Tensor, y_true: torch.Tensor) -> float:
    """1 − Var[y_true − y_pred] / Var[y_true]; NaN when y_true is constant.

    1 is a perfect prediction, 0 is as good as predicting the mean, below 0 is worse.
    """
    var_true = torch.var(y_true, unbiased=False)
    if var_true.item() == 0.0:
        return float("nan")
    return float(1.0 - torch.var(y_true - y_pred, unbiased=False) / var_true)


class ValueNormalizer(nn.Module):
    """Running mean and standard deviation of returns (MAPPO's ValueNorm, without PopArt).

    Exponential moving averages of the batch mean and mean square with weight `beta` per
    `update`, debiased like Adam's moments, so the first update gives exactly that batch's
    statistics and beta → 1 gives the average over all batches. The variance is floored at
    `min_var` (std ≥ 0.1 by default). State (float64 buffers) lives in `state_dict`.
    """

    running_mean: torch.Tensor
    running_mean_sq: torch.Tensor
    debiasing_term: torch.Tensor

    def __init__(self, *, beta: float = 0.99999, epsilon: float = 1e-5, min_var: float = 1e-2):
        super().__init__()
        if not 0.0 < beta < 1.0:
            raise ValueError(f"beta must be in (0, 1), got {beta}")
        self.beta, self.epsilon, self.min_var = beta, epsilon, min_var
        self.register_buffer("running_mean", torch.zeros((), dtype=torch.float64))
        self.register_buffer("running_mean_sq", torch.zeros((), dtype=torch.float64))
        self.register_buffer("debiasing_term", torch.zeros((), dtype=torch.float64))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Fold the batch `x` (any shape, all elements count) into the running statistics."""
        x = x.detach().to(torch.float64)
        weight = self.beta
        self.running_mean.mul_(weight).add_((1.0 - weight) * x.mean())
        self.running_mean_sq.mul_(weight).add_((1.0 - weight) * (x * x).mean())
        self.debiasing_term.mul_(weight).add_(1.0 - weight)

    def mean_var(self) -> tuple[torch.Tensor, torch.Tensor]:
        """The debiased running mean and variance (float64 scalars)."""
        debias = self.debiasing_term.clamp(min=self.epsilon)
        mean = self.running_mean / debias
        mean_sq = self.running_mean_sq / debias
        return mean, (mean_sq - mean * mean).clamp(min=self.min_var)

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        """(x − mean) / std, in the dtype of `x`."""
        mean, var = self.mean_var()
        return ((x - mean) / var.sqrt()).to(x.dtype)

    def denormalize(self, x: torch.Tensor) -> torch.Tensor:
        """x · std + mean, in the dtype of `x`."""
        mean, var = self.mean_var()
        return (x * var.sqrt() + mean).to(x.dtype)
