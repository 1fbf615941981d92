"""`ShapingCurriculum`: hand-worked windows, the strict threshold, off for good, state."""

from __future__ import annotations

import io

import pytest
import torch

from league import GameResult
from mappo.algorithm.curriculum import CurriculumConfig, ShapingCurriculum


def game(goals_for: int, goals_against: int = 0, opponent_id: str = "bot_naive") -> GameResult:
    return GameResult.from_goals(
        opponent_id=opponent_id,
        goals_for=goals_for,
        goals_against=goals_against,
        policy_version=0,
    )


SCORED, BLANK = game(1), game(0)


def curriculum(window: int = 4, threshold: float = 0.75) -> ShapingCurriculum:
    return ShapingCurriculum(CurriculumConfig(window=window, threshold=threshold))


def test_defaults_are_the_design_values() -> None:
    config = CurriculumConfig()
    assert (config.enabled, config.threshold) == (True, 0.75)
    fresh = ShapingCurriculum()
    assert fresh.shaping
    assert fresh.scoring_fraction == 0.0  # an empty window


def test_switches_off_once_a_full_window_scores_often_enough() -> None:
    c = curriculum()
    # 3 of 3 scored: fraction 1.0, but the window of 4 is not full yet
    assert not c.record([SCORED] * 3)
    assert c.shaping
    assert c.scoring_fraction == 1.0
    # 4 of 4: 1.0 > 0.75, the switch happens in this call
    assert c.record([SCORED])
    assert not c.shaping


def test_the_threshold_is_strict() -> None:
    c = curriculum()
    # [0, 1, 1, 1]: 3 / 4 = 0.75 is not more than 0.75
    assert not c.record([BLANK, SCORED, SCORED, SCORED])
    assert c.scoring_fraction == 0.75
    assert c.shaping
    # [1, 1, 1, 1] after the oldest game leaves the window: 1.0
    assert c.record([SCORED])
    assert not c.shaping


def test_only_the_last_window_counts() -> None:
    c = curriculum()
    c.record([BLANK] * 10)
    assert c.scoring_fraction == 0.0
    # [0, 1, 1, 1] then [1, 1, 1, 1]
    c.record([SCORED] * 3)
    assert c.scoring_fraction == 0.75
    assert c.shaping
    c.record([SCORED])
    assert not c.shaping


def test_scoring_means_at_least_one_goal_whatever_the_result() -> None:
    c = curriculum(window=2, threshold=0.4)
    # a 1-3 loss scored, a 0-0 draw did not: 1 / 2 = 0.5 > 0.4
    assert c.record([game(1, 3), game(0, 0)])
    assert not c.shaping


def test_off_for_good() -> None:
    c = curriculum()
    assert c.record([SCORED] * 4)
    assert not c.record([BLANK] * 8)  # reports a switch only once
    assert not c.shaping
    assert c.scoring_fraction == 0.0
    assert not c.record([SCORED] * 4)
    assert not c.shaping


def test_disabled_means_never_shaped() -> None:
    c = ShapingCurriculum(CurriculumConfig(enabled=False, window=4))
    assert not c.shaping
    assert not c.record([SCORED] * 4)
    assert not c.shaping


def test_state_round_trips_through_the_strict_loader() -> None:
    c = curriculum()
    c.record([BLANK, SCORED, SCORED])
    buffer = io.BytesIO()
    torch.save(c.state_dict(), buffer)
    buffer.seek(0)
    restored = curriculum()
    restored.load_state_dict(torch.load(buffer, weights_only=True))
    assert restored.shaping
    assert restored.scoring_fraction == pytest.approx(2 / 3)
    # both go on identically: [0, 1, 1, 1] (0.75, on), then [1, 1, 1, 1] (off)
    for results in ([SCORED], [SCORED]):
        assert c.record(results) == restored.record(results)
        assert c.shaping == restored.shaping
    assert not restored.shaping


def test_a_switched_off_state_stays_off_after_loading() -> None:
    c = curriculum()
    c.record([SCORED] * 4)
    restored = curriculum()
    restored.load_state_dict(c.state_dict())
    assert not restored.shaping
    assert not restored.record([BLANK] * 4)
    assert not restored.shaping


def test_counting_policies_skips_the_handcrafted_teams() -> None:
    c = ShapingCurriculum(CurriculumConfig(window=2, threshold=0.5, count="policies"))
    # goals against bots fill nothing: shaping stays on however often the team scores
    assert not c.record([game(3, opponent_id="bot_random")] * 10)
    assert c.shaping
    assert c.scoring_fraction == 0.0
    # against the latest policy and a snapshot: [0, 1] is 0.5, not more than 0.5; then [1, 1]
    assert not c.record([game(0, opponent_id="latest"), game(1, opponent_id="snapshot_10")])
    assert c.scoring_fraction == 0.5
    assert c.record([game(1, opponent_id="bot_naive"), game(2, opponent_id="polyak")])
    assert not c.shaping


def test_counting_all_games_lets_a_bot_switch_shaping_off() -> None:
    c = ShapingCurriculum(CurriculumConfig(window=2, threshold=0.5))
    assert c.record([game(3, opponent_id="bot_random")] * 2)


def test_threshold_one_keeps_shaping_on() -> None:
    c = curriculum(window=2, threshold=1.0)
    assert not c.record([SCORED] * 50)
    assert c.shaping


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"threshold": 1.5}, "threshold"),
        ({"threshold": -0.1}, "threshold"),
        ({"window": 0}, "window"),
        ({"window": 2.5}, "window"),
        ({"count": "bots"}, "count"),
    ],
)
def test_config_validation(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        CurriculumConfig(**kwargs)
