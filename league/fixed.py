"""A fixed handcrafted opponent: every game is played against one `football_env.teams` bot.

Useful to train against `random` or `naive` before self-play, and in the learning tests.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from league.checkpoint import check_keys, new_window
from league.config import FixedConfig
from league.core import (
    METRIC_SIZE,
    GameResult,
    OpponentChoice,
    OpponentKind,
    StateDict,
    Weights,
    handcrafted_id,
    metric_p,
    metric_win_rate,
)
from league.formulas import windowed_win_rate


class FixedOpponent:
    """Always the handcrafted team `team`; logs its win rate against the learner."""

    def __init__(self, *, team: str = "random", window: int = 1000) -> None:
        self.config = FixedConfig(team=team, window=window)
        self._choice = OpponentChoice(
            opponent_id=handcrafted_id(team), kind=OpponentKind.HANDCRAFTED, team_name=team
        )
        self._outcomes = new_window(window)

    @classmethod
    def from_config(cls, config: FixedConfig, *, seed: int = 0) -> FixedOpponent:
        del seed  # nothing to draw
        return cls(team=config.team, window=config.window)

    def sample(self) -> OpponentChoice:
        return self._choice

    def describe(self, opponent_id: str) -> OpponentChoice:
        if opponent_id != self._choice.opponent_id:
            raise KeyError(
                f"the fixed opponent is {self._choice.opponent_id!r}, not {opponent_id!r}"
            )
        return self._choice

    def opponent_weights(self, opponent_id: str) -> Weights | None:
        self.describe(opponent_id)
        return None

    def record(self, results: Sequence[GameResult]) -> None:
        for result in results:
            self.describe(result.opponent_id)
        self._outcomes.extend(result.outcome for result in results)

    def on_learner_update(self, weights: Weights, iteration: int) -> None:
        del weights, iteration  # a bot does not change

    def metrics(self) -> dict[str, float]:
        opponent = self._choice.opponent_id
        out = {METRIC_SIZE: 1.0, metric_p(opponent): 1.0}
        if self._outcomes:
            out[metric_win_rate(opponent)] = windowed_win_rate(
                learner_outcomes=self._outcomes, window=self.config.window, min_games=1
            )
        return out

    def state_dict(self) -> StateDict:
        return {"outcomes": list(self._outcomes)}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        check_keys(state, ["outcomes"], "FixedOpponent")
        self._outcomes = new_window(self.config.window, state["outcomes"])
