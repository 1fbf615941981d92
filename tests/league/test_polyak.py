"""The Polyak-averaged opponent: averaging, freezing, unfreezing and checkpoints."""

from pathlib import Path

import pytest
import torch

from league.config import PolyakConfig
from league.core import (
    METRIC_POLYAK_FROZEN,
    METRIC_POLYAK_LAG,
    POLYAK_ID,
    GameResult,
    OpponentKind,
    metric_win_rate,
)
from league.formulas import DRAW, LOSS, WIN
from league.polyak import PolyakOpponent


def weights(value: float) -> dict[str, torch.Tensor]:
    return {"w": torch.full((2,), value), "b": torch.tensor([value])}


def results(*outcomes: float) -> list[GameResult]:
    return [
        GameResult(opponent_id=POLYAK_ID, outcome=o, goals_for=0, goals_against=0, policy_version=0)
        for o in outcomes
    ]


def test_first_update_copies_then_averages() -> None:
    scheme = PolyakOpponent(PolyakConfig(alpha=0.5, min_games=1, window=4))
    learner = weights(0.0)
    scheme.on_learner_update(learner, iteration=0)
    learner["w"].fill_(100.0)  # the learner changes its own tensors; the copy must not
    choice = scheme.sample()
    assert (choice.opponent_id, choice.kind, choice.version) == (
        POLYAK_ID,
        OpponentKind.WEIGHTS,
        0,
    )
    torch.testing.assert_close(scheme.opponent_weights(POLYAK_ID), weights(0.0))
    # α = 0.5: 0.5·4 + 0.5·0 = 2, then 0.5·4 + 0.5·2 = 3
    scheme.on_learner_update(weights(4.0), iteration=1)
    torch.testing.assert_close(scheme.opponent_weights(POLYAK_ID), weights(2.0))
    scheme.on_learner_update(weights(4.0), iteration=2)
    torch.testing.assert_close(scheme.opponent_weights(POLYAK_ID), weights(3.0))
    assert scheme.sample().version == 2


def test_old_versions_stay_unchanged() -> None:
    scheme = PolyakOpponent(PolyakConfig(alpha=0.5))
    scheme.on_learner_update(weights(0.0), iteration=0)
    version_0 = scheme.opponent_weights(POLYAK_ID)
    scheme.on_learner_update(weights(4.0), iteration=1)
    torch.testing.assert_close(version_0, weights(0.0))  # a worker's cached copy of version 0


def test_sample_before_initial_weights_fails_clearly() -> None:
    with pytest.raises(RuntimeError, match="on_learner_update"):
        PolyakOpponent(PolyakConfig()).sample()


def test_not_frozen_before_min_games() -> None:
    # min_games = 3: two losses are not enough evidence to freeze
    scheme = PolyakOpponent(PolyakConfig(min_games=3, window=5))
    scheme.record(results(LOSS, LOSS))
    assert not scheme.frozen
    assert scheme.metrics()[metric_win_rate(POLYAK_ID)] == 0.5  # held at the prior
    # third game: learner mean (0 + 0 + 0.5) / 3 ≈ 0.167 < 0.55 → frozen
    scheme.record(results(DRAW))
    assert scheme.frozen


def test_freeze_and_unfreeze_sequence() -> None:
    scheme = PolyakOpponent(PolyakConfig(alpha=0.5, freeze_threshold=0.55, window=4, min_games=2))
    scheme.on_learner_update(weights(0.0), iteration=0)
    # [W, L]: mean 0.5 < 0.55 → frozen; learner updates leave θ₂ alone
    scheme.record(results(WIN, LOSS))
    assert scheme.frozen
    scheme.on_learner_update(weights(8.0), iteration=1)
    scheme.on_learner_update(weights(8.0), iteration=2)
    torch.testing.assert_close(scheme.opponent_weights(POLYAK_ID), weights(0.0))
    metrics = scheme.metrics()
    assert metrics[METRIC_POLYAK_FROZEN] == 1.0
    assert metrics[METRIC_POLYAK_LAG] == 2.0  # iterations 1 and 2 were skipped
    assert scheme.sample().version == 0
    # [W, L, W, D]: mean 2.5 / 4 = 0.625 >= 0.55 → unfrozen
    scheme.record(results(WIN, DRAW))
    assert not scheme.frozen
    # the next update moves θ₂ again: 0.5·8 + 0.5·0 = 4
    scheme.on_learner_update(weights(8.0), iteration=3)
    torch.testing.assert_close(scheme.opponent_weights(POLYAK_ID), weights(4.0))
    assert scheme.sample().version == 3
    # window 4 after [L, L]: [W, D, L, L] → mean 1.5 / 4 = 0.375 → frozen again
    scheme.record(results(LOSS, LOSS))
    assert scheme.frozen
    assert scheme.metrics()[metric_win_rate(POLYAK_ID)] == pytest.approx(1 - 0.375)


def test_threshold_is_reached_at_equality() -> None:
    # threshold 0.5, [W, L] → mean exactly 0.5: reached → not frozen
    scheme = PolyakOpponent(PolyakConfig(freeze_threshold=0.5, window=2, min_games=2))
    scheme.record(results(WIN, LOSS))
    assert not scheme.frozen


def test_repeated_iteration_is_ignored() -> None:
    scheme = PolyakOpponent(PolyakConfig(alpha=0.5))
    scheme.on_learner_update(weights(0.0), iteration=0)
    scheme.on_learner_update(weights(4.0), iteration=1)
    scheme.on_learner_update(weights(4.0), iteration=1)  # republished: no second average
    torch.testing.assert_close(scheme.opponent_weights(POLYAK_ID), weights(2.0))


def test_unknown_ids_are_rejected() -> None:
    scheme = PolyakOpponent(PolyakConfig())
    bad = GameResult(
        opponent_id="latest", outcome=WIN, goals_for=1, goals_against=0, policy_version=0
    )
    with pytest.raises(ValueError, match="only the opponent 'polyak'"):
        scheme.record([bad])
    with pytest.raises(KeyError):
        scheme.describe("latest")


def test_checkpoint_round_trip(tmp_path: Path) -> None:
    scheme = PolyakOpponent(PolyakConfig(alpha=0.5, window=4, min_games=2))
    scheme.on_learner_update(weights(0.0), iteration=0)
    scheme.record(results(WIN, LOSS, LOSS))
    scheme.on_learner_update(weights(8.0), iteration=1)
    assert scheme.frozen
    torch.save(scheme.state_dict(), tmp_path / "polyak.pt")
    state = torch.load(tmp_path / "polyak.pt", weights_only=True)
    restored = PolyakOpponent(PolyakConfig(alpha=0.5, window=4, min_games=2))
    restored.load_state_dict(state)
    assert restored.frozen
    assert restored.metrics() == scheme.metrics()
    assert restored.sample() == scheme.sample()
    torch.testing.assert_close(restored.opponent_weights(POLYAK_ID), weights(0.0))
    # both continue the same way: [L, L, W, W] → mean 0.5, still frozen; then [L, W, W, W]
    for s in (scheme, restored):
        s.record(results(WIN, WIN))
        s.on_learner_update(weights(8.0), iteration=2)
        s.record(results(WIN))
        s.on_learner_update(weights(8.0), iteration=3)
    assert not restored.frozen
    torch.testing.assert_close(restored.opponent_weights(POLYAK_ID), weights(4.0))
    torch.testing.assert_close(
        restored.opponent_weights(POLYAK_ID), scheme.opponent_weights(POLYAK_ID)
    )
