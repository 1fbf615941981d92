"""The reward-shaping curriculum: shaping on until the learning team scores often, then off.

Shaping stays on until, over the last `window` finished games (a full window), the learning
team scored at least one goal in more than `threshold` of them; then it is off for good. The
state (the window and the switch) is checkpointed with the learner.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from league.core import GameResult


@dataclass(frozen=True)
class CurriculumConfig:
    enabled: bool = True  # False: shaping never on
    threshold: float = 0.75
    window: int = 100

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold <= 1.0:
            raise ValueError(f"curriculum.threshold must be in [0, 1], got {self.threshold}")
        if not isinstance(self.window, int) or self.window < 1:
            raise ValueError(f"curriculum.window must be a positive int, got {self.window!r}")


class ShapingCurriculum:
    def __init__(self, config: CurriculumConfig | None = None) -> None:
        self.config = config or CurriculumConfig()
        self.shaping = self.config.enabled
        self._scored: deque[bool] = deque(maxlen=self.config.window)

    def record(self, results: Iterable[GameResult]) -> bool:
        """Fold in finished games; returns True when this call switched shaping off."""
        for result in results:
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
