"""The single-opponent schemes' shared behaviour (`SelfPlay`, `FixedOpponent`) and the
learner-iteration guard of `PolyakOpponent` and `League`."""

from __future__ import annotations

import logging

import pytest
import torch

from league.config import (
    FixedConfig,
    LeagueConfig,
    PolyakConfig,
    SchemeConfig,
    SelfPlayConfig,
)
from league.core import (
    LATEST_ID,
    METRIC_SIZE,
    GameResult,
    OpponentChoice,
    OpponentKind,
    handcrafted_id,
    metric_p,
    metric_win_rate,
)
from league.fixed import FixedOpponent
from league.formulas import DRAW, LOSS, WIN
from league.polyak import PolyakOpponent
from league.self_play import SelfPlay
from league.single import SingleOpponentScheme, is_new_iteration
from league.snapshots import League

BOT = handcrafted_id("naive")  # "bot_naive"


def result(opponent_id: str, outcome: float) -> GameResult:
    return GameResult(
        opponent_id=opponent_id, outcome=outcome, goals_for=0, goals_against=0, policy_version=0
    )


def schemes(window: int) -> list[tuple[SingleOpponentScheme, str]]:
    """Each single-opponent scheme with the id of its one opponent."""
    return [
        (SelfPlay(SelfPlayConfig(window=window)), LATEST_ID),
        (FixedOpponent(FixedConfig(team="naive", window=window)), BOT),
    ]


def test_the_base_needs_a_subclass() -> None:
    choice = OpponentChoice(opponent_id=LATEST_ID, kind=OpponentKind.LATEST)
    with pytest.raises(TypeError, match="abstract"):
        SingleOpponentScheme(choice=choice, window=3)  # type: ignore[abstract]


@pytest.mark.parametrize("index", [0, 1])
def test_metrics_state_dict_layout_and_round_trip(index: int) -> None:
    scheme, opponent = schemes(window=3)[index]
    scheme.on_learner_update({"w": torch.ones(1)}, iteration=0)  # changes nothing
    assert scheme.metrics() == {METRIC_SIZE: 1.0, metric_p(opponent): 1.0}
    # Window 3 of [W, L, D, W]: [L, D, W] -> learner mean 1.5 / 3 = 0.5 -> opponent's w 0.5.
    scheme.record([result(opponent, o) for o in (WIN, LOSS, DRAW, WIN)])
    assert scheme.metrics() == {
        METRIC_SIZE: 1.0,
        metric_p(opponent): 1.0,
        metric_win_rate(opponent): pytest.approx(0.5),
    }
    assert scheme.state_dict() == {"outcomes": [LOSS, DRAW, WIN]}
    restored = schemes(window=3)[index][0]
    restored.load_state_dict(scheme.state_dict())
    assert restored.metrics() == scheme.metrics()
    # A shorter window keeps the newest outcomes: [D, W] -> mean 0.75 -> w 0.25.
    short = schemes(window=2)[index][0]
    short.load_state_dict({"outcomes": [LOSS, DRAW, WIN]})
    assert short.state_dict() == {"outcomes": [DRAW, WIN]}
    assert short.metrics()[metric_win_rate(opponent)] == pytest.approx(0.25)


@pytest.mark.parametrize(("index", "owner"), [(0, "SelfPlay"), (1, "FixedOpponent")])
def test_load_names_the_scheme_on_wrong_keys(index: int, owner: str) -> None:
    scheme, _ = schemes(window=3)[index]
    with pytest.raises(KeyError, match=f"{owner} state dict has keys \\['games'\\]"):
        scheme.load_state_dict({"games": []})


def test_self_play_rejects_other_ids() -> None:
    scheme = SelfPlay(SelfPlayConfig(window=3))
    with pytest.raises(KeyError, match="self-play has only the opponent 'latest', not 'bot_x'"):
        scheme.describe("bot_x")
    with pytest.raises(KeyError, match="not 'bot_x'"):
        scheme.opponent_weights("bot_x")
    with pytest.raises(ValueError, match="'latest', got a result for 'bot_x'"):
        scheme.record([result(LATEST_ID, WIN), result("bot_x", WIN)])
    assert scheme.state_dict() == {"outcomes": []}  # a rejected batch records nothing


def test_fixed_opponent_rejects_other_ids() -> None:
    scheme = FixedOpponent(FixedConfig(team="naive", window=3))
    assert scheme.describe(BOT) == OpponentChoice(
        opponent_id=BOT, kind=OpponentKind.HANDCRAFTED, team_name="naive"
    )
    with pytest.raises(KeyError, match="the fixed opponent is 'bot_naive', not 'latest'"):
        scheme.describe(LATEST_ID)
    with pytest.raises(KeyError, match="not 'latest'"):
        scheme.opponent_weights(LATEST_ID)
    with pytest.raises(KeyError, match="the fixed opponent is 'bot_naive', not 'latest'"):
        scheme.record([result(BOT, WIN), result(LATEST_ID, WIN)])
    assert scheme.state_dict() == {"outcomes": []}


def test_is_new_iteration_warns_on_old_ones(caplog: pytest.LogCaptureFixture) -> None:
    log = logging.getLogger("league.test")
    with caplog.at_level(logging.WARNING, logger="league.test"):
        assert is_new_iteration(latest=None, iteration=0, logger=log)
        assert is_new_iteration(latest=5, iteration=6, logger=log)
        assert not caplog.records
        assert not is_new_iteration(latest=5, iteration=5, logger=log)
        assert not is_new_iteration(latest=5, iteration=3, logger=log)
    assert [r.getMessage() for r in caplog.records] == [
        "ignoring learner iteration 5: already at iteration 5",
        "ignoring learner iteration 3: already at iteration 5",
    ]
    assert {r.name for r in caplog.records} == {"league.test"}


@pytest.mark.parametrize(
    ("make", "config", "logger_name"),
    [
        (PolyakOpponent, PolyakConfig(), "league.polyak"),
        (League, LeagueConfig(), "league.snapshots"),
    ],
)
def test_schemes_ignore_old_iterations_on_their_logger(
    make: type, config: SchemeConfig, logger_name: str, caplog: pytest.LogCaptureFixture
) -> None:
    scheme = make(config)
    scheme.on_learner_update({"w": torch.zeros(1)}, iteration=0)
    scheme.on_learner_update({"w": torch.ones(1)}, iteration=4)
    before = scheme.state_dict()
    with caplog.at_level(logging.WARNING, logger=logger_name):
        scheme.on_learner_update({"w": torch.full((1,), 9.0)}, iteration=4)
    assert [(r.name, r.getMessage()) for r in caplog.records] == [
        (logger_name, "ignoring learner iteration 4: already at iteration 4")
    ]
    after = scheme.state_dict()
    assert after.keys() == before.keys()
    assert after["latest_iteration"] == before["latest_iteration"] == 4
    assert repr(after) == repr(before)  # weights included: nothing moved
