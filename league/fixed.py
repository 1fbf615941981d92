"""A fixed handcrafted opponent: every game is played against one `football_env.teams` bot.

Useful to train against `random` or `naive` before self-play, and in the learning tests.
"""

from __future__ import annotations

from league.config import FixedConfig
from league.core import OpponentChoice, OpponentKind, handcrafted_id
from league.single import SingleOpponentScheme


class FixedOpponent(SingleOpponentScheme):
    """Always the handcrafted team `team`; logs its win rate against the learner.

    `describe`, `opponent_weights` and `record` raise `KeyError` for any other opponent id.
    """

    def __init__(self, *, team: str = "random", window: int = 1000) -> None:
        self.config = FixedConfig(team=team, window=window)
        choice = OpponentChoice(
            opponent_id=handcrafted_id(team), kind=OpponentKind.HANDCRAFTED, team_name=team
        )
        super().__init__(choice=choice, window=window)

    @classmethod
    def from_config(cls, config: FixedConfig, *, seed: int = 0) -> FixedOpponent:
        del seed  # nothing to draw
        return cls(team=config.team, window=config.window)

    def _unknown_opponent(self, opponent_id: str) -> str:
        return f"the fixed opponent is {self._choice.opponent_id!r}, not {opponent_id!r}"
