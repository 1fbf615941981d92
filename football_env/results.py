"""Summaries of finished games: W/D/L, mean outcome with its standard error, goals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from football_env import core
from football_env.params import AWAY, HOME


@dataclass(frozen=True)
class MatchSummary:
    """Results of a batch of games, from the home team's side."""

    games: int
    wins: int
    draws: int
    losses: int
    mean_outcome: float  # win 1, draw 0.5, loss 0
    outcome_stderr: float  # standard error of `mean_outcome`; nan for one game
    home_goals_per_game: float
    away_goals_per_game: float


def summarise(final_score: np.ndarray) -> MatchSummary:
    """Summary of games with final scores [G, 2] (home, away goals)."""
    final_score = np.asarray(final_score)
    if final_score.ndim != 2 or final_score.shape[1] != 2 or len(final_score) == 0:
        raise ValueError(f"final_score must be [G, 2] with G >= 1, got {final_score.shape}")
    home_outcome = core.outcome(final_score)[:, HOME]  # [G]
    games = len(final_score)
    stderr = float(home_outcome.std(ddof=1) / np.sqrt(games)) if games > 1 else float("nan")
    return MatchSummary(
        games=games,
        wins=int((home_outcome == 1.0).sum()),
        draws=int((home_outcome == 0.5).sum()),
        losses=int((home_outcome == 0.0).sum()),
        mean_outcome=float(home_outcome.mean()),
        outcome_stderr=stderr,
        home_goals_per_game=float(final_score[:, HOME].mean()),
        away_goals_per_game=float(final_score[:, AWAY].mean()),
    )
