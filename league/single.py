"""What the schemes with one unchanging opponent share, and the learner-iteration guard.

`SingleOpponentScheme` is the base of `SelfPlay` (always the latest policy) and
`FixedOpponent` (always one handcrafted bot): each passes its `OpponentChoice` and says how
it rejects another opponent id; the base samples, records and logs the learner's last
`window` outcomes, and saves them as `{"outcomes": [...]}`.

`is_new_iteration` is the check `PolyakOpponent` and `League` run at the top of
`on_learner_update`.
"""

from __future__ import annotations

import abc
import logging
from collections.abc import Mapping, Sequence
from typing import Any

from league.checkpoint import check_keys, new_window
from league.core import (
    METRIC_SIZE,
    GameResult,
    OpponentChoice,
    StateDict,
    Weights,
    metric_p,
    metric_win_rate,
)
from league.formulas import windowed_win_rate

_OUTCOMES = "outcomes"  # state-dict key: the learner's last `window` outcomes, oldest first


class SingleOpponentScheme(abc.ABC):
    """Every game is played against `choice`; logs its win rate over the last `window` games.

    Nothing is random and no weights are kept. The win rate is 1 − the learner's mean outcome
    over the window, logged from the first game on.
    """

    def __init__(self, *, choice: OpponentChoice, window: int) -> None:
        self._choice = choice
        self._window = window
        self._outcomes = new_window(window)

    @abc.abstractmethod
    def _unknown_opponent(self, opponent_id: str) -> str:
        """The `KeyError` message of `describe` for an id other than the scheme's."""

    def _check_result(self, result: GameResult) -> None:
        """Raises for a result against another opponent (here: `describe`'s `KeyError`)."""
        self.describe(result.opponent_id)

    def sample(self) -> OpponentChoice:
        return self._choice

    def describe(self, opponent_id: str) -> OpponentChoice:
        if opponent_id != self._choice.opponent_id:
            raise KeyError(self._unknown_opponent(opponent_id))
        return self._choice

    def opponent_weights(self, opponent_id: str) -> Weights | None:
        self.describe(opponent_id)
        return None

    def record(self, results: Sequence[GameResult]) -> None:
        for result in results:
            self._check_result(result)
        self._outcomes.extend(result.outcome for result in results)

    def on_learner_update(self, weights: Weights, iteration: int) -> None:
        del weights, iteration  # the opponent never changes (or is the workers' own policy)

    def metrics(self) -> dict[str, float]:
        opponent = self._choice.opponent_id
        out = {METRIC_SIZE: 1.0, metric_p(opponent): 1.0}
        if self._outcomes:
            out[metric_win_rate(opponent)] = windowed_win_rate(
                learner_outcomes=self._outcomes, window=self._window, min_games=1
            )
        return out

    def state_dict(self) -> StateDict:
        return {_OUTCOMES: list(self._outcomes)}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        check_keys(state, [_OUTCOMES], type(self).__name__)
        self._outcomes = new_window(self._window, state[_OUTCOMES])


def is_new_iteration(*, latest: int | None, iteration: int, logger: logging.Logger) -> bool:
    """Whether learner `iteration` comes after `latest` (None: none seen yet).

    An old or repeated iteration is logged as ignored on the caller's `logger`, e.g. latest 5:
    iteration 6 is new, iteration 5 or 3 is not.
    """
    if latest is not None and iteration <= latest:
        logger.warning("ignoring learner iteration %d: already at iteration %d", iteration, latest)
        return False
    return True
