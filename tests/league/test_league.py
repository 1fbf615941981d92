"""The snapshot league: cadence, win-rate rules, sampling frequencies and checkpoints."""

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from league.config import LeagueConfig
from league.core import (
    LATEST_ID,
    METRIC_SIZE,
    GameResult,
    OpponentKind,
    handcrafted_id,
    metric_p,
    metric_win_rate,
    snapshot_id,
)
from league.formulas import DRAW, LOSS, WIN, sampling_probabilities
from league.snapshots import League


def weights(value: float) -> dict[str, torch.Tensor]:
    return {"w": torch.full((3,), value)}


def results(opponent_id: str, outcomes: list[float]) -> list[GameResult]:
    return [
        GameResult(
            opponent_id=opponent_id, outcome=o, goals_for=0, goals_against=0, policy_version=0
        )
        for o in outcomes
    ]


def league_with_snapshots(iterations: int, *, seed: int = 0, **config: Any) -> League:
    """A league of `LeagueConfig(**config)` that saw learner iterations 0 .. `iterations` - 1."""
    league = League(LeagueConfig(**config), seed=seed)
    for it in range(iterations):
        league.on_learner_update(weights(float(it)), iteration=it)
    return league


def test_snapshot_every_ten_iterations() -> None:
    league = league_with_snapshots(35, snapshot_every=10)
    # iterations 0..34: snapshots at 0, 10, 20, 30
    assert league.member_ids == [snapshot_id(i) for i in (0, 10, 20, 30)]
    choice = league.describe(snapshot_id(20))
    assert (choice.kind, choice.version) == (OpponentKind.WEIGHTS, 20)
    torch.testing.assert_close(league.opponent_weights(snapshot_id(20)), weights(20.0))


def test_snapshot_cadence_with_skipped_iterations() -> None:
    # The learner publishes iterations 0, 7, 12, 19, 23: a snapshot once 10 have passed
    # since the last one → 0, 12 (12 − 0 >= 10), 23 (23 − 12 >= 10)
    league = League(LeagueConfig(snapshot_every=10))
    for it in (0, 7, 12, 19, 23):
        league.on_learner_update(weights(float(it)), iteration=it)
    assert league.member_ids == [snapshot_id(i) for i in (0, 12, 23)]


def test_snapshot_weights_are_copies() -> None:
    league = League(LeagueConfig(snapshot_every=1))
    learner = weights(1.0)
    league.on_learner_update(learner, iteration=0)
    learner["w"].add_(5.0)  # the learner trains on in place
    torch.testing.assert_close(league.opponent_weights(snapshot_id(0)), weights(1.0))


def test_win_rates_held_at_half_until_min_games_then_windowed() -> None:
    league = league_with_snapshots(2, snapshot_every=1, window=10, min_games=4)
    a, b = snapshot_id(0), snapshot_id(1)
    league.record(results(a, [WIN, WIN, WIN]))  # 3 games < 4 → still 0.5
    assert league.win_rates() == {a: 0.5, b: 0.5}
    league.record(results(a, [DRAW]))  # learner mean (3 + 0.5) / 4 = 0.875 → w = 0.125
    assert league.win_rates()[a] == pytest.approx(0.125)
    # 10 losses fill the window: only the last 10 count → learner mean 0 → w = 1
    league.record(results(a, [LOSS] * 10))
    assert league.win_rates()[a] == 1.0
    # p ∝ w²: [1², 0.5²] = [1, 0.25] → [0.8, 0.2]
    assert league.probabilities() == pytest.approx({a: 0.8, b: 0.2})


def test_beaten_snapshot_is_no_longer_sampled() -> None:
    league = league_with_snapshots(2, snapshot_every=1, window=10, min_games=2)
    league.record(results(snapshot_id(0), [WIN, WIN]))  # w = 0 → p = 0
    assert league.probabilities()[snapshot_id(0)] == 0.0
    assert {league.sample().opponent_id for _ in range(200)} == {snapshot_id(1)}


def test_psi_zero_samples_uniformly() -> None:
    league = league_with_snapshots(3, snapshot_every=1, psi=0.0, window=10, min_games=1)
    league.record(results(snapshot_id(0), [WIN]))  # w = 0, yet ψ = 0 ignores it
    assert league.probabilities() == pytest.approx(dict.fromkeys(league.member_ids, 1 / 3))


def test_empirical_frequencies_match_probabilities() -> None:
    league = league_with_snapshots(4, snapshot_every=1, window=20, min_games=4, seed=7)
    ids = league.member_ids
    # learner means 0.75, 0.5, 0.25 and the 0.5 prior → w = [0.25, 0.5, 0.75, 0.5]
    league.record(results(ids[0], [WIN, WIN, WIN, LOSS]))
    league.record(results(ids[1], [WIN, LOSS, DRAW, DRAW]))
    league.record(results(ids[2], [WIN, LOSS, LOSS, LOSS]))
    p = sampling_probabilities(win_rates=np.array([0.25, 0.5, 0.75, 0.5]), psi=2.0)
    # w² = [1/16, 4/16, 9/16, 4/16], Σ = 18/16 → p = [1, 4, 9, 4] / 18
    np.testing.assert_allclose(p, np.array([1, 4, 9, 4]) / 18)
    assert list(league.probabilities().values()) == pytest.approx(list(p))
    n = 20_000
    draws = [league.sample().opponent_id for _ in range(n)]
    freq = np.array([draws.count(i) for i in ids]) / n
    # binomial standard error sqrt(p(1 − p)/n) <= 0.0036; allow 5 of them
    np.testing.assert_allclose(freq, p, atol=5 * np.sqrt(0.25 / n))


def test_same_seed_same_samples_different_seed_different() -> None:
    def draws(seed: int) -> list[str]:
        league = league_with_snapshots(50, snapshot_every=5, seed=seed)
        return [league.sample().opponent_id for _ in range(50)]

    assert draws(3) == draws(3)
    assert draws(3) != draws(4)


def test_handcrafted_and_latest_members() -> None:
    league = League(
        LeagueConfig(handcrafted=("naive", "teamwork"), include_latest=True, min_games=1)
    )
    # fixed members exist before any learner update and can be sampled
    assert league.member_ids == [handcrafted_id("naive"), handcrafted_id("teamwork"), LATEST_ID]
    assert league.sample().kind in (OpponentKind.HANDCRAFTED, OpponentKind.LATEST)
    choice = league.describe(handcrafted_id("naive"))
    assert (choice.kind, choice.team_name) == (OpponentKind.HANDCRAFTED, "naive")
    assert league.opponent_weights(handcrafted_id("naive")) is None
    assert league.opponent_weights(LATEST_ID) is None
    league.on_learner_update(weights(0.0), iteration=0)
    assert league.member_ids[-1] == snapshot_id(0)
    # the learner always beats "naive" → w = 0 → p = 0; other three share by w² = 0.25 each
    league.record(results(handcrafted_id("naive"), [WIN]))
    assert league.probabilities() == pytest.approx(
        {
            handcrafted_id("naive"): 0.0,
            handcrafted_id("teamwork"): 1 / 3,
            LATEST_ID: 1 / 3,
            snapshot_id(0): 1 / 3,
        }
    )


def test_max_size_evicts_the_oldest_snapshot_but_keeps_fixed_members() -> None:
    league = League(LeagueConfig(snapshot_every=1, max_size=2, handcrafted=("naive",)))
    for it in range(4):
        league.on_learner_update(weights(float(it)), iteration=it)
    assert league.member_ids == [handcrafted_id("naive"), snapshot_id(2), snapshot_id(3)]
    # late results for an evicted snapshot are dropped; never-seen ids are an error
    league.record(results(snapshot_id(0), [WIN]))
    with pytest.raises(ValueError, match="never in the league"):
        league.record(results("snapshot_99", [WIN]))
    with pytest.raises(KeyError):
        league.describe(snapshot_id(0))


def test_keep_first_keeps_the_first_snapshot_and_evicts_the_next_oldest() -> None:
    config = LeagueConfig(snapshot_every=1, max_size=3, keep_first=True, handcrafted=("naive",))
    league = League(config)
    for it in range(6):
        league.on_learner_update(weights(float(it)), iteration=it)
    assert league.member_ids == [
        handcrafted_id("naive"),
        snapshot_id(0),
        snapshot_id(4),
        snapshot_id(5),
    ]
    assert torch.equal(league.opponent_weights(snapshot_id(0))["w"], weights(0.0)["w"])
    # the first snapshot stays drawable, and a restored league still keeps it
    restored = League(config)
    restored.load_state_dict(league.state_dict())
    restored.on_learner_update(weights(6.0), iteration=6)
    assert restored.member_ids[1:] == [snapshot_id(0), snapshot_id(5), snapshot_id(6)]


def test_empty_league_fails_clearly() -> None:
    with pytest.raises(RuntimeError, match="league is empty"):
        League(LeagueConfig()).sample()


def test_metrics() -> None:
    league = league_with_snapshots(2, snapshot_every=1, min_games=1)
    league.record(results(snapshot_id(0), [DRAW]))
    metrics = league.metrics()
    assert metrics[METRIC_SIZE] == 2.0
    assert metrics[metric_win_rate(snapshot_id(0))] == 0.5
    assert metrics[metric_p(snapshot_id(0))] + metrics[metric_p(snapshot_id(1))] == pytest.approx(
        1.0
    )


def test_checkpoint_round_trip_same_table_and_samples(tmp_path: Path) -> None:
    config = LeagueConfig(
        snapshot_every=2, window=30, min_games=5, max_size=6, handcrafted=("naive",)
    )
    league = League(config, seed=11)
    rng = np.random.default_rng(0)
    for it in range(20):
        league.on_learner_update(weights(float(it)), iteration=it)
        for _ in range(3):
            choice = league.sample()
            league.record(results(choice.opponent_id, list(rng.choice([LOSS, DRAW, WIN], size=4))))
    path = tmp_path / "league.pt"
    torch.save(league.state_dict(), path)
    restored = League(config, seed=999)
    restored.load_state_dict(torch.load(path, weights_only=True))

    assert restored.member_ids == league.member_ids
    assert restored.win_rates() == league.win_rates()
    assert restored.probabilities() == league.probabilities()
    assert restored.metrics() == league.metrics()
    for opponent_id in league.member_ids:
        assert restored.describe(opponent_id) == league.describe(opponent_id)
        original = league.opponent_weights(opponent_id)
        if original is not None:
            torch.testing.assert_close(restored.opponent_weights(opponent_id), original)
    assert [restored.sample() for _ in range(100)] == [league.sample() for _ in range(100)]
    # and they keep agreeing: the snapshot cadence and evictions continue from the same point
    for s in (league, restored):
        s.on_learner_update(weights(20.0), iteration=20)
        s.on_learner_update(weights(21.0), iteration=21)
    assert restored.member_ids == league.member_ids
    assert [restored.sample() for _ in range(100)] == [league.sample() for _ in range(100)]


def test_checkpoint_with_different_fixed_members_is_rejected() -> None:
    state = League(LeagueConfig(handcrafted=("naive",))).state_dict()
    with pytest.raises(ValueError, match="fixed members"):
        League(LeagueConfig(handcrafted=("teamwork",))).load_state_dict(state)


def test_checkpoint_with_a_smaller_window_keeps_the_last_games() -> None:
    league = league_with_snapshots(1, window=10, min_games=2)
    league.record(results(snapshot_id(0), [LOSS] * 5 + [WIN] * 2))
    smaller = League(LeagueConfig(window=2, min_games=2))
    smaller.load_state_dict(league.state_dict())
    assert smaller.win_rates() == {snapshot_id(0): 0.0}  # only the last 2 (wins) remain
