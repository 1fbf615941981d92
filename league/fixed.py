"""A fixed handcrafted opponent: every game is played against one `football_env.teams` bot.

Useful to train against `random` or `naive` before self-play, and in the learning tests.
"""

from __future__ import annotations

from league.config import FixedConfig
from league.core import OpponentChoice, OpponentKind, handcrafted_id
from league.single import SingleOpponentScheme


class FixedOpponent(SingleOpponentScheme):
    """Always the handcrafted team `config.team`; logs its win rate against the learner.

    `describe`, `opponent_weights` and `record` raise `KeyError` for any other opponent id.
    """

    def __init__(self, config: FixedConfig) -> None:
        self.config = config
        choice = OpponentChoice(
            opponent_id=handcrafted_id(config.team),
            kind=OpponentKind.HANDCRAFTED,
            team_name=config.team,
        )
        super().__init__(choice=choice, window=config.window)

    def _unknown_opponent(self, opponent_id: str) -> str:
        return f"the fixed opponent is {self._choice.opponent_id!r}, not {opponent_id!r}"
