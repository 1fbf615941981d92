"""Worked examples of the league math, with the hand arithmetic in the comments."""

import numpy as np
import pytest
import torch

from league.formulas import (
    DRAW,
    LOSS,
    WIN,
    game_outcome,
    polyak_update,
    sampling_probabilities,
    windowed_mean,
    windowed_win_rate,
)


def reference_probabilities(win_rates: list[float], psi: float) -> list[float]:
    """p_i = w_i^ψ / Σ_j w_j^ψ, written as a plain loop."""
    powers = [w**psi for w in win_rates]
    total = sum(powers)
    return [x / total for x in powers]


def test_probabilities_hand_case() -> None:
    # w = [0.5, 0.25], ψ = 2: w^ψ = [0.25, 0.0625], Σ = 0.3125 → p = [0.8, 0.2]
    p = sampling_probabilities(win_rates=np.array([0.5, 0.25]), psi=2.0)
    np.testing.assert_allclose(p, [0.8, 0.2])
    # ψ = 1: p = [0.5, 0.25] / 0.75 = [2/3, 1/3]
    p = sampling_probabilities(win_rates=np.array([0.5, 0.25]), psi=1.0)
    np.testing.assert_allclose(p, [2 / 3, 1 / 3])


def test_probabilities_match_plain_loop() -> None:
    rng = np.random.default_rng(0)
    for psi in (0.5, 1.0, 2.0, 3.7):
        w = rng.uniform(0.01, 1.0, size=7)
        np.testing.assert_allclose(
            sampling_probabilities(win_rates=w, psi=psi), reference_probabilities(list(w), psi)
        )


def test_psi_zero_is_uniform_even_with_zero_win_rates() -> None:
    # ψ = 0: every w^0 = 1 (0^0 taken as 1) → p = 1/4 each
    p = sampling_probabilities(win_rates=np.array([0.9, 0.1, 0.0, 0.5]), psi=0.0)
    np.testing.assert_allclose(p, [0.25] * 4)


def test_large_psi_concentrates_on_the_strongest() -> None:
    # ψ = 50: (0.6 / 0.7)^50 ≈ 4.5e-4, so nearly all mass goes to w = 0.7
    p = sampling_probabilities(win_rates=np.array([0.3, 0.7, 0.6]), psi=50.0)
    assert p[1] > 0.999
    # ψ = 1e4 would underflow 0.3^ψ, 0.7^ψ and 0.6^ψ to 0 in linear space; in log space it
    # is a clean one-hot on the strongest.
    p = sampling_probabilities(win_rates=np.array([0.3, 0.7, 0.6]), psi=1e4)
    np.testing.assert_allclose(p, [0.0, 1.0, 0.0])
    # Ties among the strongest share the mass.
    p = sampling_probabilities(win_rates=np.array([0.7, 0.2, 0.7]), psi=1e4)
    np.testing.assert_allclose(p, [0.5, 0.0, 0.5])


def test_win_rate_to_zero_gives_probability_to_zero() -> None:
    # w_0 = ε, w_1 = 0.5, ψ = 2: p_0 = ε² / (ε² + 0.25) → 0 as ε → 0
    previous = 1.0
    for eps in (1e-1, 1e-2, 1e-3, 1e-4):
        p0 = sampling_probabilities(win_rates=np.array([eps, 0.5]), psi=2.0)[0]
        assert p0 == pytest.approx(eps**2 / (eps**2 + 0.25))
        assert p0 < previous
        previous = p0
    assert sampling_probabilities(win_rates=np.array([0.0, 0.5]), psi=2.0)[0] == 0.0


def test_all_zero_win_rates_are_uniform() -> None:
    # 0^2 / Σ 0^2 = 0/0: no opponent is preferred → uniform
    p = sampling_probabilities(win_rates=np.zeros(3), psi=2.0)
    np.testing.assert_allclose(p, [1 / 3] * 3)


@pytest.mark.parametrize(
    ("win_rates", "psi", "match"),
    [
        (np.array([0.5]), -1.0, "psi"),
        (np.array([0.5]), float("nan"), "psi"),
        (np.array([]), 1.0, "non-empty"),
        (np.array([1.5]), 1.0, r"\[0, 1\]"),
        (np.array([-0.1]), 1.0, r"\[0, 1\]"),
    ],
)
def test_probabilities_reject_bad_input(win_rates: np.ndarray, psi: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        sampling_probabilities(win_rates=win_rates, psi=psi)


def test_polyak_hand_case() -> None:
    # α = 0.5: 0.5·[4, 6] + 0.5·[0, 2] = [2, 4]
    target = {"w": torch.tensor([0.0, 2.0])}
    out = polyak_update(target=target, source={"w": torch.tensor([4.0, 6.0])}, alpha=0.5)
    assert out is target
    torch.testing.assert_close(target["w"], torch.tensor([2.0, 4.0]))


def test_polyak_small_alpha_and_alpha_one() -> None:
    # α = 0.01: 0.01·10 + 0.99·0 = 0.1; then 0.01·10 + 0.99·0.1 = 0.199
    target = {"w": torch.zeros(2, dtype=torch.float64)}
    source = {"w": torch.full((2,), 10.0, dtype=torch.float64)}
    polyak_update(target=target, source=source, alpha=0.01)
    torch.testing.assert_close(target["w"], torch.full((2,), 0.1, dtype=torch.float64))
    polyak_update(target=target, source=source, alpha=0.01)
    torch.testing.assert_close(target["w"], torch.full((2,), 0.199, dtype=torch.float64))
    # α = 1 copies the source exactly
    polyak_update(target=target, source=source, alpha=1.0)
    assert torch.equal(target["w"], source["w"])


def test_polyak_keeps_dtype_and_copies_integer_buffers() -> None:
    target = {"w": torch.zeros(3), "steps": torch.tensor(5)}
    source = {"w": torch.ones(3, dtype=torch.float64), "steps": torch.tensor(9)}
    polyak_update(target=target, source=source, alpha=0.25)
    assert target["w"].dtype == torch.float32
    torch.testing.assert_close(target["w"], torch.full((3,), 0.25))
    assert int(target["steps"]) == 9  # integers cannot be averaged: copied


@pytest.mark.parametrize("alpha", [0.0, -0.1, 1.01])
def test_polyak_rejects_alpha_outside_unit_interval(alpha: float) -> None:
    with pytest.raises(ValueError, match=r"alpha must be in \(0, 1\]"):
        polyak_update(target={"w": torch.zeros(1)}, source={"w": torch.zeros(1)}, alpha=alpha)


def test_polyak_rejects_mismatched_state_dicts() -> None:
    with pytest.raises(KeyError, match="differ in keys"):
        polyak_update(target={"a": torch.zeros(1)}, source={"b": torch.zeros(1)}, alpha=0.5)
    with pytest.raises(ValueError, match="shape mismatch"):
        polyak_update(target={"a": torch.zeros(1)}, source={"a": torch.zeros(2)}, alpha=0.5)


def test_game_outcome() -> None:
    assert game_outcome(goals_for=2, goals_against=1) == WIN == 1.0
    assert game_outcome(goals_for=1, goals_against=1) == DRAW == 0.5
    assert game_outcome(goals_for=0, goals_against=3) == LOSS == 0.0


def test_windowed_mean_counts_only_the_last_window() -> None:
    # last 3 of [0, 0, 1, 0.5, 1] are [1, 0.5, 1] → mean 2.5 / 3
    values = [0.0, 0.0, 1.0, 0.5, 1.0]
    assert windowed_mean(values=values, window=3, min_games=1) == pytest.approx(2.5 / 3)
    assert windowed_mean(values=values, window=10, min_games=1) == pytest.approx(0.5)
    assert windowed_mean(values=values, window=10, min_games=6) is None
    assert windowed_mean(values=[], window=10, min_games=0) is None


def test_windowed_win_rate_window_rule() -> None:
    # The learner lost 5 games, then won 5: window 5 sees only the wins → opponent w = 1 − 1 = 0
    outcomes = [LOSS] * 5 + [WIN] * 5
    assert windowed_win_rate(learner_outcomes=outcomes, window=5, min_games=5) == 0.0
    # window 10 sees all: learner mean 0.5 → w = 0.5
    assert windowed_win_rate(learner_outcomes=outcomes, window=10, min_games=5) == 0.5
    # draws count 0.5: [draw, draw, loss, win] → learner mean 2/4 → w = 0.5; [draw, loss] → 0.75
    assert windowed_win_rate(learner_outcomes=[DRAW, DRAW, LOSS, WIN], window=4, min_games=1) == 0.5
    assert windowed_win_rate(learner_outcomes=[DRAW, LOSS], window=4, min_games=1) == 0.75


def test_windowed_win_rate_min_games_rule() -> None:
    # 99 learner wins: still below min_games = 100 → held at 0.5
    assert windowed_win_rate(learner_outcomes=[WIN] * 99, window=1000, min_games=100) == 0.5
    # the 100th game: the learner won all 100 → w = 0
    assert windowed_win_rate(learner_outcomes=[WIN] * 100, window=1000, min_games=100) == 0.0
    assert windowed_win_rate(learner_outcomes=[], window=10, min_games=0, prior=0.3) == 0.3


def test_windowed_mean_rejects_bad_window() -> None:
    with pytest.raises(ValueError, match="window must be >= 1"):
        windowed_mean(values=[1.0], window=0, min_games=0)
    with pytest.raises(ValueError, match="min_games"):
        windowed_mean(values=[1.0], window=5, min_games=6)
