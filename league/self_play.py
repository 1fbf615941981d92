"""Self-play: the opponent is always the learner's latest policy."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from league.checkpoint import check_keys, new_window
from league.config import SelfPlayConfig
from league.core import (
    LATEST_ID,
    METRIC_SIZE,
    GameResult,
    OpponentChoice,
    OpponentKind,
    StateDict,
    Weights,
    metric_p,
    metric_win_rate,
)
from league.formulas import windowed_win_rate

_CHOICE = OpponentChoice(opponent_id=LATEST_ID, kind=OpponentKind.LATEST)


class SelfPlay:
    """Every game is played against the latest policy (`OpponentKind.LATEST`).

    Nothing is random and no weights are kept; the scheme only logs the latest policy's win
    rate against itself over the last `window` games (near 0.5 when both sides play alike).
    """

    def __init__(self, *, window: int = 1000) -> None:
        self.config = SelfPlayConfig(window=window)
        self._outcomes = new_window(window)

    @classmethod
    def from_config(cls, config: SelfPlayConfig, *, seed: int = 0) -> SelfPlay:
        del seed  # nothing to draw
        return cls(window=config.window)

    def sample(self) -> OpponentChoice:
        return _CHOICE

    def describe(self, opponent_id: str) -> OpponentChoice:
        if opponent_id != LATEST_ID:
            raise KeyError(f"self-play has only the opponent {LATEST_ID!r}, not {opponent_id!r}")
        return _CHOICE

    def opponent_weights(self, opponent_id: str) -> Weights | None:
        self.describe(opponent_id)
        return None

    def record(self, results: Sequence[GameResult]) -> None:
        for result in results:
            if result.opponent_id != LATEST_ID:
                raise ValueError(
                    f"self-play has only the opponent {LATEST_ID!r}, got a result for "
                    f"{result.opponent_id!r}"
                )
        self._outcomes.extend(result.outcome for result in results)

    def on_learner_update(self, weights: Weights, iteration: int) -> None:
        del weights, iteration  # the workers already run the latest policy

    def metrics(self) -> dict[str, float]:
        out = {METRIC_SIZE: 1.0, metric_p(LATEST_ID): 1.0}
        if self._outcomes:
            out[metric_win_rate(LATEST_ID)] = windowed_win_rate(
                learner_outcomes=self._outcomes, window=self.config.window, min_games=1
            )
        return out

    def state_dict(self) -> StateDict:
        return {"outcomes": list(self._outcomes)}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        check_keys(state, ["outcomes"], "SelfPlay")
        self._outcomes = new_window(self.config.window, state["outcomes"])
