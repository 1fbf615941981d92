"""The tanh-squashed diagonal Gaussian of the policy, as small pure functions.

Actions are a = tanh(u) with u ~ N(mean, exp(log_std)²) per dimension, so they lie in (-1, 1).
The change of variables gives

    log π(a) = Σ_d [ log N(u_d; mean_d, std_d) − log(1 − tanh(u_d)²) ],   u = atanh(a),

with the Jacobian term computed stably as log(1 − tanh(u)²) = 2·(log 2 − u − softplus(−2u)).

Sampled actions are clamped to ±(1 − ACTION_EPS) before they are returned and every log-prob of
a stored action is computed from that clamped value, so the log-prob written by a rollout
worker and the one recomputed by the learner are the same function of the same float32 number
(the first PPO ratio is exactly 1, even for saturated actions).

The entropy of a squashed Gaussian has no closed form. `gaussian_entropy` is the entropy of
the pre-tanh Gaussian, H(u) = H(a) − E[log(1 − tanh(u)²)] ≥ H(a) (the log-Jacobian is ≤ 0);
`squashed_log_prob_pre_tanh` of a reparameterised sample gives the unbiased estimate −log π(ã).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

ACTION_EPS = 1e-6  # sampled actions are clamped to ±(1 − ACTION_EPS)
LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0  # bounds applied to the learned log-std
LOG_2 = math.log(2.0)
HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


def log_tanh_jacobian(pre_tanh: torch.Tensor) -> torch.Tensor:
    """log(1 − tanh(u)²), elementwise and finite for any finite u.

    pre_tanh  # [..., D]
    returns   # [..., D]
    """
    return 2.0 * (LOG_2 - pre_tanh - F.softplus(-2.0 * pre_tanh))


def gaussian_log_prob(
    *, x: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor
) -> torch.Tensor:
    """Elementwise log density of N(mean, exp(log_std)²) at `x` (all broadcast to `[..., D]`)."""
    z = (x - mean) * torch.exp(-log_std)
    return -0.5 * z * z - log_std - HALF_LOG_2PI


def squashed_log_prob_pre_tanh(
    *, pre_tanh: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor
) -> torch.Tensor:
    """log π(tanh(u)) from the pre-tanh value u, summed over the action dimensions.

    pre_tanh, mean  # [..., D]
    log_std         # [..., D] or [D]
    returns         # [...]
    """
    log_normal = gaussian_log_prob(x=pre_tanh, mean=mean, log_std=log_std)
    return (log_normal - log_tanh_jacobian(pre_tanh)).sum(dim=-1)


def squashed_log_prob(
    *, action: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor
) -> torch.Tensor:
    """log π(a) of actions in [-1, 1] (clamped to ±(1 − ACTION_EPS) first).

    action, mean  # [..., D]
    log_std       # [..., D] or [D]
    returns       # [...]
    """
    bound = 1.0 - ACTION_EPS
    pre_tanh = torch.atanh(action.clamp(-bound, bound))
    return squashed_log_prob_pre_tanh(pre_tanh=pre_tanh, mean=mean, log_std=log_std)


def squash(pre_tanh: torch.Tensor) -> torch.Tensor:
    """The action tanh(u), clamped to ±(1 − ACTION_EPS); same shape as `pre_tanh`."""
    bound = 1.0 - ACTION_EPS
    return torch.tanh(pre_tanh).clamp(-bound, bound)


def sample_pre_tanh(
    *, mean: torch.Tensor, log_std: torch.Tensor, generator: torch.Generator | None = None
) -> torch.Tensor:
    """A reparameterised sample u = mean + std·ε, ε ~ N(0, I); shape of `mean` `[..., D]`."""
    noise = torch.randn(mean.shape, generator=generator, dtype=mean.dtype, device=mean.device)
    return mean + torch.exp(log_std) * noise


def gaussian_entropy(*, log_std: torch.Tensor) -> torch.Tensor:
    """Entropy of the pre-tanh diagonal Gaussian, Σ_d (½ + ½·log 2π + log std_d).

    log_std  # [..., D]
    returns  # [...]
    """
    return (0.5 + HALF_LOG_2PI + log_std).sum(dim=-1)
