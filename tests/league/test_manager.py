"""LeagueManager over each scheme, self-play, results and full checkpoints."""

from pathlib import Path

import pytest
import torch

from league.config import LeagueConfig, PolyakConfig, SchemeConfig, SelfPlayConfig
from league.core import (
    LATEST_ID,
    METRIC_GAMES_TOTAL,
    POLYAK_ID,
    GameResult,
    OpponentChoice,
    OpponentKind,
    metric_games,
    metric_p,
    metric_win_rate,
    snapshot_id,
)
from league.formulas import DRAW, LOSS, WIN
from league.manager import LeagueManager, make_scheme
from league.polyak import PolyakOpponent
from league.self_play import SelfPlay
from league.snapshots import League


def weights(value: float) -> dict[str, torch.Tensor]:
    return {"layer.weight": torch.full((2, 2), value), "layer.bias": torch.full((2,), value)}


def result(opponent_id: str, outcome: float) -> GameResult:
    return GameResult(
        opponent_id=opponent_id, outcome=outcome, goals_for=0, goals_against=0, policy_version=0
    )


def test_game_result_from_goals_and_validation() -> None:
    r = GameResult.from_goals(opponent_id="x", goals_for=3, goals_against=1, policy_version=7)
    assert (r.outcome, r.goals_for, r.goals_against, r.policy_version) == (WIN, 3, 1, 7)
    assert (
        GameResult.from_goals(
            opponent_id="x", goals_for=0, goals_against=0, policy_version=0
        ).outcome
        == DRAW
    )
    assert isinstance(result("x", 1).outcome, float)
    with pytest.raises(ValueError, match="outcome must be one of"):
        result("x", 0.7)


def test_opponent_choice_fields_match_kind() -> None:
    with pytest.raises(ValueError, match="version"):
        OpponentChoice(opponent_id="s", kind=OpponentKind.WEIGHTS)
    with pytest.raises(ValueError, match="team_name"):
        OpponentChoice(opponent_id="b", kind=OpponentKind.HANDCRAFTED)
    with pytest.raises(ValueError, match="version"):
        OpponentChoice(opponent_id=LATEST_ID, kind=OpponentKind.LATEST, version=3)


def test_self_play_always_latest() -> None:
    scheme = SelfPlay(SelfPlayConfig(window=4))
    scheme.on_learner_update(weights(1.0), iteration=0)
    assert {scheme.sample() for _ in range(10)} == {
        OpponentChoice(opponent_id=LATEST_ID, kind=OpponentKind.LATEST)
    }
    assert scheme.opponent_weights(LATEST_ID) is None
    assert metric_win_rate(LATEST_ID) not in scheme.metrics()  # no games yet
    # window 4 of [L, W, W, D, L]: [W, W, D, L] → learner mean 2.5 / 4 → latest's w = 0.375
    scheme.record([result(LATEST_ID, o) for o in (LOSS, WIN, WIN, DRAW, LOSS)])
    assert scheme.metrics()[metric_win_rate(LATEST_ID)] == pytest.approx(0.375)
    with pytest.raises(ValueError, match="only the opponent 'latest'"):
        scheme.record([result(POLYAK_ID, WIN)])


@pytest.mark.parametrize(
    ("config", "scheme_type"),
    [(SelfPlayConfig(), SelfPlay), (PolyakConfig(), PolyakOpponent), (LeagueConfig(), League)],
)
def test_make_scheme(config: SchemeConfig, scheme_type: type) -> None:
    scheme = make_scheme(config, seed=1)
    assert isinstance(scheme, scheme_type)
    assert scheme.config == config  # type: ignore[attr-defined]


def test_make_scheme_rejects_other_objects() -> None:
    with pytest.raises(TypeError, match="LeagueConfig"):
        make_scheme({"name": "league"})  # type: ignore[arg-type]


def test_manager_serves_choices_and_versioned_weights() -> None:
    manager = LeagueManager(make_scheme(PolyakConfig(alpha=0.5)))
    manager.on_learner_update(weights(0.0), iteration=0)
    choice = manager.sample()
    assert (choice.opponent_id, choice.version) == (POLYAK_ID, 0)
    manager.on_learner_update(weights(2.0), iteration=1)
    # the reply carries the version it is: 1, newer than the sampled choice's 0
    reply = manager.fetch_weights(POLYAK_ID)
    assert reply.choice.version == 1
    torch.testing.assert_close(reply.weights, weights(1.0))  # 0.5·2 + 0.5·0


def test_manager_counts_games_per_opponent() -> None:
    manager = LeagueManager(make_scheme(LeagueConfig(snapshot_every=1)))
    manager.on_learner_update(weights(0.0), iteration=0)
    manager.on_learner_update(weights(1.0), iteration=1)
    manager.record([result(snapshot_id(0), WIN), result(snapshot_id(1), LOSS)])
    manager.record([result(snapshot_id(0), DRAW)])
    assert manager.games_played() == {snapshot_id(0): 2, snapshot_id(1): 1}
    metrics = manager.metrics()
    assert metrics[METRIC_GAMES_TOTAL] == 3.0
    assert metrics[metric_games(snapshot_id(0))] == 2.0
    assert metric_p(snapshot_id(1)) in metrics
    # a bad batch is rejected whole: nothing is counted
    with pytest.raises(ValueError, match="never in the league"):
        manager.record([result(snapshot_id(0), WIN), result("nobody", WIN)])
    assert manager.games_played() == {snapshot_id(0): 2, snapshot_id(1): 1}


@pytest.mark.parametrize(
    "config",
    [
        SelfPlayConfig(window=8),
        PolyakConfig(alpha=0.3, window=8, min_games=4),
        LeagueConfig(snapshot_every=3, window=8, min_games=4, handcrafted=("naive",)),
    ],
)
def test_manager_checkpoint_round_trip(tmp_path: Path, config: SchemeConfig) -> None:
    manager = LeagueManager(make_scheme(config, seed=5))
    outcomes = [WIN, LOSS, DRAW, WIN, WIN, LOSS, DRAW]
    for it in range(12):
        manager.on_learner_update(weights(float(it)), iteration=it)
        choices = [manager.sample() for _ in range(3)]
        manager.record(
            [result(c.opponent_id, outcomes[(it + k) % 7]) for k, c in enumerate(choices)]
        )
    torch.save(manager.state_dict(), tmp_path / "manager.pt")
    restored = LeagueManager(make_scheme(config, seed=123))
    restored.load_state_dict(torch.load(tmp_path / "manager.pt", weights_only=True))

    assert restored.metrics() == manager.metrics()
    assert restored.games_played() == manager.games_played()
    for _ in range(20):
        choice = manager.sample()
        assert restored.sample() == choice
        mine, theirs = (
            manager.fetch_weights(choice.opponent_id),
            restored.fetch_weights(choice.opponent_id),
        )
        assert theirs.choice == mine.choice
        if mine.weights is None:
            assert theirs.weights is None
        else:
            torch.testing.assert_close(theirs.weights, mine.weights)


def test_manager_rejects_checkpoint_of_another_scheme() -> None:
    state = LeagueManager(make_scheme(SelfPlayConfig())).state_dict()
    with pytest.raises(ValueError, match="SelfPlay"):
        LeagueManager(make_scheme(LeagueConfig())).load_state_dict(state)
    with pytest.raises(KeyError, match="expected"):
        LeagueManager(make_scheme(SelfPlayConfig())).load_state_dict({"scheme": "SelfPlay"})
