"""The reward-shaping curriculum: shaping on until the learning team scores often, then off.

Shaping stays on until, over the last `window` finished games that count (a full window),
the learning team scored at least one goal in more than `threshold` of them; then it is off
for good. The state (the window and the switch) is checkpointed with the learner.

Which games count (`count`):

- "all": every game the learning team played (the paper's rule).
- "policies": only games against policies (self-play, snapshots, the Polyak copy), not
  against handcrafted teams. With bots in the opponent pool, "all" switches shaping off as
  soon as the team scores against `random`: in `laptop_2v2` (league with the random and
  naive teams) that happened before update 50, and the run then learned from goals alone
  (0.18 against naive after 1,000 updates, 0.80 with shaping kept on; issue 13).

`threshold: 1.0` keeps shaping on for the whole run (no window can exceed it).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Literal

from league.core import GameResult, is_handcrafted_id

CountedGames = Literal["all", "policies"]
COUNTED_GAMES: tuple[CountedGames, ...] = ("all", "policies")


@dataclass(frozen=True)
class CurriculumConfig:
    enabled: bool = True  # False: shaping never on
    threshold: float = 0.75
    window: int = 100
    count: CountedGames = "all"  # which games fill the window: all, or only against policies

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold <= 1.0:
            raise ValueError(f"curriculum.threshold must be in [0, 1], got {self.threshold}")
        if not isinstance(self.window, int) or self.window < 1:
            raise ValueError(f"curriculum.window must be a positive int, got {self.window!r}")
        if self.count not in COUNTED_GAMES:
            raise ValueError(f"curriculum.count must be one of {COUNTED_GAMES}, got {self.count!r}")


class ShapingCurriculum:
    def __init__(self, config: CurriculumConfig | None = None) -> None:
        self.config = config or CurriculumConfig()
        self.shaping = self.config.enabled
        self._scored: deque[bool] = deque(maxlen=self.config.window)

    def counts(self, result: GameResult) -> bool:
        """Whether `result` goes into the window (`CurriculumConfig.count`)."""
        return self.config.count == "all" or not is_handcrafted_id(result.opponent_id)

    def record(self, results: Iterable[GameResult]) -> bool:
        """Fold in finished games; returns True when this call switched shaping off."""
        for result in results:
            if self.counts(result):
                self._scored.append(result.goals_for > 0)
        full = len(self._scored) == self.config.window
        if self.shaping and full and self.scoring_fraction > self.config.threshold:
            self.shaping = False
            return True
        return False

    @property
    def scoring_fraction(self) -> float:
        """Fraction of the games in the window in which the learning team scored."""
        return sum(self._scored) / len(self._scored) if self._scored else 0.0

    def state_dict(self) -> dict[str, Any]:
        return {"shaping": self.shaping, "scored": [bool(s) for s in self._scored]}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.shaping = bool(state["shaping"])
        self._scored = deque((bool(s) for s in state["scored"]), maxlen=self.config.window)
