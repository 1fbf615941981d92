"""The math of the opponent schemes, as small pure functions.

| function | formula |
|---|---|
| `sampling_probabilities` | p_i = w_i^ψ / Σ_j w_j^ψ |
| `polyak_update` | θ₂ ← α·θ₁ + (1 − α)·θ₂, in place on θ₂ |
| `windowed_mean` | mean of the last `window` values, `None` while fewer than `min_games` |
| `windowed_win_rate` | opponent win rate 1 − `windowed_mean(learner outcomes)`, or `prior` |
| `game_outcome` | win 1, draw 0.5, loss 0 from the goals of one side |

Outcomes are always from the learning team's view (win 1, draw 0.5, loss 0), so an opponent's
win rate against the current policy is 1 − the learner's average outcome against it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, MutableMapping

import numpy as np
import torch

WIN, DRAW, LOSS = 1.0, 0.5, 0.0
OUTCOMES = (LOSS, DRAW, WIN)


def game_outcome(*, goals_for: int, goals_against: int) -> float:
    """Outcome of one game for the side that scored `goals_for`: win 1, draw 0.5, loss 0."""
    if goals_for > goals_against:
        return WIN
    if goals_for < goals_against:
        return LOSS
    return DRAW


def sampling_probabilities(*, win_rates: np.ndarray, psi: float) -> np.ndarray:
    """Opponent sampling probabilities p_i = w_i^ψ / Σ_j w_j^ψ.

    Args:
        win_rates: [K] each opponent's win rate w_i ∈ [0, 1] against the current policy.
        psi: the exponent ψ >= 0. ψ = 0 is uniform (0⁰ is taken as 1); large ψ concentrates
            the mass on the strongest opponents.

    Returns:
        p: [K] float64, non-negative, summing to 1. When every w_i is 0 (and ψ > 0) the
        formula is 0/0 and the result is uniform: no opponent is preferred over another.

    Computed in log space, so a large ψ never underflows to all zeros: it tends to a uniform
    split over the opponents with the largest w.
    """
    w = np.asarray(win_rates, dtype=np.float64)  # [K]
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"win_rates must be a non-empty 1-D array, got shape {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0.0) or np.any(w > 1.0):
        raise ValueError(f"win_rates must lie in [0, 1], got {w}")
    if not (np.isfinite(psi) and psi >= 0.0):
        raise ValueError(f"psi must be a finite number >= 0, got {psi}")
    if psi == 0.0 or not np.any(w > 0.0):
        return np.full(w.shape, 1.0 / w.size)
    with np.errstate(divide="ignore"):
        logits = psi * np.log(w)  # [K], -inf where w_i = 0
    weights = np.exp(logits - logits.max())  # [K], the largest is exactly 1
    return weights / weights.sum()


def polyak_update(
    *,
    target: MutableMapping[str, torch.Tensor],
    source: Mapping[str, torch.Tensor],
    alpha: float,
) -> MutableMapping[str, torch.Tensor]:
    """Polyak averaging θ₂ ← α·θ₁ + (1 − α)·θ₂, in place on `target`, which is returned.

    Args:
        target: θ₂, a state dict of tensors, updated in place (each tensor keeps its dtype
            and device).
        source: θ₁, a state dict with the same keys and shapes (any device).
        alpha: the step α ∈ (0, 1]; α = 1 copies the source.

    Entries that are not floating point (integer buffers such as step counters) cannot be
    averaged and are copied from the source.
    """
    if not 0.0 < alpha <= 1.0:
        raise ValueError(f"alpha must be in (0, 1], got {alpha}")
    if target.keys() != source.keys():
        missing = sorted(set(target) ^ set(source))
        raise KeyError(f"target and source state dicts differ in keys: {missing}")
    with torch.no_grad():
        for key, theta2 in target.items():
            theta1 = source[key]
            if theta1.shape != theta2.shape:
                raise ValueError(
                    f"shape mismatch for {key!r}: target {tuple(theta2.shape)}, "
                    f"source {tuple(theta1.shape)}"
                )
            theta1 = theta1.to(device=theta2.device, dtype=theta2.dtype)
            if theta2.is_floating_point():
                theta2.lerp_(theta1, alpha)  # θ₂ + α(θ₁ − θ₂)
            else:
                theta2.copy_(theta1)
    return target


def windowed_mean(*, values: Iterable[float], window: int, min_games: int) -> float | None:
    """Mean of the last `window` values (oldest first), or `None` while fewer than `min_games`.

    Args:
        values: [N] the learner's outcomes against one opponent, oldest first.
        window: how many of the most recent values count (>= 1).
        min_games: how many values the window must hold before the mean is defined (0 to
            `window`; 0 gives `None` only for an empty history).
    """
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    if not 0 <= min_games <= window:
        raise ValueError(f"min_games must be in [0, window={window}], got {min_games}")
    recent = np.fromiter(values, dtype=np.float64)[-window:]  # [min(N, window)]
    if recent.size == 0 or recent.size < min_games:
        return None
    return float(recent.mean())


def windowed_win_rate(
    *, learner_outcomes: Iterable[float], window: int, min_games: int, prior: float = 0.5
) -> float:
    """An opponent's win rate against the current policy, the w_i of the league rule.

    Args:
        learner_outcomes: [N] the learning team's outcomes (win 1, draw 0.5, loss 0) in games
            against this opponent, oldest first.
        window: only the last `window` games count.
        min_games: until the window holds this many games the win rate is `prior`.
        prior: the win rate assumed before enough games are played (0.5: an even match).

    Returns:
        1 − mean(last `window` learner outcomes), or `prior` while fewer than `min_games`.
    """
    learner_mean = windowed_mean(values=learner_outcomes, window=window, min_games=min_games)
    return prior if learner_mean is None else 1.0 - learner_mean
