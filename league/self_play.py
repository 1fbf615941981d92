"""Self-play: the opponent is always the learner's latest policy."""

from __future__ import annotations

from league.config import SelfPlayConfig
from league.core import LATEST_ID, GameResult, OpponentChoice, OpponentKind
from league.single import SingleOpponentScheme

_CHOICE = OpponentChoice(opponent_id=LATEST_ID, kind=OpponentKind.LATEST)


class SelfPlay(SingleOpponentScheme):
    """Every game is played against the latest policy (`OpponentKind.LATEST`).

    Nothing is random and no weights are kept; the scheme only logs the latest policy's win
    rate against itself over the last `window` games (near 0.5 when both sides play alike).
    """

    def __init__(self, config: SelfPlayConfig) -> None:
        self.config = config
        super().__init__(choice=_CHOICE, window=config.window)

    def _unknown_opponent(self, opponent_id: str) -> str:
        return f"self-play has only the opponent {LATEST_ID!r}, not {opponent_id!r}"

    def _check_result(self, result: GameResult) -> None:
        if result.opponent_id != LATEST_ID:
            raise ValueError(
                f"self-play has only the opponent {LATEST_ID!r}, got a result for "
                f"{result.opponent_id!r}"
            )
