"""The fixed handcrafted opponent scheme."""

from __future__ import annotations

import pytest

from league import (
    FixedConfig,
    FixedOpponent,
    GameResult,
    LeagueManager,
    OpponentKind,
    make_scheme,
)
from league.config import config_from_dict
from league.core import handcrafted_id, metric_win_rate


def test_always_the_same_bot_and_its_win_rate():
    scheme = FixedOpponent(FixedConfig(team="naive", window=3))
    choice = scheme.sample()
    assert choice.kind is OpponentKind.HANDCRAFTED
    assert choice.team_name == "naive"
    assert choice.opponent_id == handcrafted_id("naive")
    assert scheme.opponent_weights(choice.opponent_id) is None
    # Learner outcomes 1, 0, 0.5, 1 with a window of 3: the bot's rate is 1 - mean(0, 0.5, 1).
    results = [
        GameResult(choice.opponent_id, outcome, 0, 0, policy_version=0)
        for outcome in (1.0, 0.0, 0.5, 1.0)
    ]
    scheme.record(results)
    assert scheme.metrics()[metric_win_rate(choice.opponent_id)] == pytest.approx(0.5)
    with pytest.raises(KeyError):
        scheme.record([GameResult("latest", 1.0, 1, 0, policy_version=0)])


def test_state_round_trip_and_config():
    manager = LeagueManager(make_scheme(config_from_dict({"name": "fixed", "team": "random"})))
    opponent = manager.sample().opponent_id
    manager.record([GameResult(opponent, 0.0, 0, 2, policy_version=1)])
    restored = LeagueManager(make_scheme(FixedConfig(team="random")))
    restored.load_state_dict(manager.state_dict())
    assert restored.metrics() == manager.metrics()
    with pytest.raises(ValueError, match=r"FixedConfig\.team must be one of"):
        FixedConfig(team="brazil")
