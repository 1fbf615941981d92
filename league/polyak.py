"""The Polyak-averaged opponent: a slowly trailing copy of the policy that waits when ahead."""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from typing import Any

from league.checkpoint import check_keys, clone_weights, new_window
from league.config import PolyakConfig
from league.core import (
    METRIC_POLYAK_FROZEN,
    METRIC_POLYAK_LAG,
    METRIC_SIZE,
    POLYAK_ID,
    GameResult,
    OpponentChoice,
    OpponentKind,
    StateDict,
    Weights,
    metric_p,
    metric_win_rate,
)
from league.formulas import polyak_update, windowed_mean, windowed_win_rate
from league.single import is_new_iteration

logger = logging.getLogger(__name__)

_STATE_KEYS = ("weights", "version", "latest_iteration", "frozen", "outcomes")


class PolyakOpponent:
    """One opponent with its own weights θ₂, moved towards the learner's θ₁ unless frozen.

    Nothing is random; `alpha`, `freeze_threshold`, `window` and `min_games` are the fields of
    its `PolyakConfig`.

    - The first `on_learner_update` (iteration 0, the initial policy) copies θ₂ = θ₁; every
      later one sets θ₂ ← α·θ₁ + (1 − α)·θ₂ unless the opponent is frozen.
    - After each `record`, the opponent is frozen while the learner's mean outcome over the
      last `window` games against it is below `freeze_threshold`, and unfrozen as soon as the
      mean reaches it. Until the window holds `min_games` games it is not frozen (it trails the
      learner like a slow self-play opponent).
    - The version of the weights is the learner iteration of their last change; the tensors of
      a version never change afterwards, so `(POLYAK_ID, version)` is a safe cache key.
    """

    def __init__(self, config: PolyakConfig) -> None:
        self.config = config
        self._weights: Weights | None = None  # θ₂
        self._version: int | None = None  # learner iteration θ₂ last changed at
        self._latest_iteration: int | None = None
        self._frozen = False
        self._outcomes = new_window(config.window)  # the learner's outcomes vs θ₂, oldest first

    @property
    def frozen(self) -> bool:
        return self._frozen

    @property
    def learner_mean(self) -> float | None:
        """The learner's mean outcome over the window; None before `min_games` games."""
        return windowed_mean(
            values=self._outcomes, window=self.config.window, min_games=self.config.min_games
        )

    def sample(self) -> OpponentChoice:
        return self.describe(POLYAK_ID)

    def describe(self, opponent_id: str) -> OpponentChoice:
        if opponent_id != POLYAK_ID:
            raise KeyError(
                f"the Polyak scheme has only the opponent {POLYAK_ID!r}, not {opponent_id!r}"
            )
        if self._version is None:
            raise RuntimeError(
                "the Polyak opponent has no weights yet: call on_learner_update with the "
                "initial policy (iteration 0) first"
            )
        return OpponentChoice(
            opponent_id=POLYAK_ID, kind=OpponentKind.WEIGHTS, version=self._version
        )

    def opponent_weights(self, opponent_id: str) -> Weights | None:
        self.describe(opponent_id)
        return self._weights

    def record(self, results: Sequence[GameResult]) -> None:
        for result in results:
            if result.opponent_id != POLYAK_ID:
                raise ValueError(
                    f"the Polyak scheme has only the opponent {POLYAK_ID!r}, got a result for "
                    f"{result.opponent_id!r}"
                )
        self._outcomes.extend(result.outcome for result in results)
        mean = self.learner_mean
        frozen = mean is not None and mean < self.config.freeze_threshold
        if frozen != self._frozen:
            logger.info(
                "Polyak opponent %s: learner mean outcome %.3f over %d games (threshold %.3f)",
                "frozen" if frozen else "unfrozen",
                mean,
                len(self._outcomes),
                self.config.freeze_threshold,
            )
        self._frozen = frozen

    def on_learner_update(self, weights: Weights, iteration: int) -> None:
        if not is_new_iteration(latest=self._latest_iteration, iteration=iteration, logger=logger):
            return
        self._latest_iteration = iteration
        if self._weights is None:
            self._weights = clone_weights(weights)
        elif self._frozen:
            return
        else:
            # A new dict, so that the tensors handed out for the previous version stay as they were.
            moved = clone_weights(self._weights)
            polyak_update(target=moved, source=weights, alpha=self.config.alpha)
            self._weights = moved
        self._version = iteration

    def metrics(self) -> dict[str, float]:
        win_rate = windowed_win_rate(
            learner_outcomes=self._outcomes,
            window=self.config.window,
            min_games=self.config.min_games,
        )
        lag = 0
        if self._version is not None and self._latest_iteration is not None:
            lag = self._latest_iteration - self._version
        return {
            METRIC_SIZE: 1.0,
            metric_p(POLYAK_ID): 1.0,
            metric_win_rate(POLYAK_ID): win_rate,
            METRIC_POLYAK_FROZEN: float(self._frozen),
            METRIC_POLYAK_LAG: float(lag),
        }

    def state_dict(self) -> StateDict:
        return {
            "weights": None if self._weights is None else dict(self._weights),
            "version": self._version,
            "latest_iteration": self._latest_iteration,
            "frozen": self._frozen,
            "outcomes": list(self._outcomes),
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        check_keys(state, _STATE_KEYS, "PolyakOpponent")
        weights = state["weights"]
        self._weights = None if weights is None else clone_weights(weights)
        self._version = state["version"]
        self._latest_iteration = state["latest_iteration"]
        self._frozen = bool(state["frozen"])
        self._outcomes = new_window(self.config.window, state["outcomes"])
