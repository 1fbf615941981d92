"""Evaluation: a policy (or a bot) against an opponent over many batched games.

    result = evaluate(policy, "naive", games=100, team_size=2, seed=0)
    result.score, result.wins, result.score_stderr, result.as_metrics("naive")

Every game is played to the end of its episode; all games of a call run in one batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from football_env.params import AWAY, HOME, EnvParams
from football_env.results import summarise as summarise_scores
from football_env.vector_env import VectorFootballEnv
from mappo import metrics as M
from mappo.networks.policy import Policy
from mappo.players import make_player


@dataclass(frozen=True)
class EvalResult:
    """Outcomes of `games` games from the evaluated side's view."""

    games: int
    wins: int
    draws: int
    losses: int
    score: float  # mean outcome: win 1, draw 0.5, loss 0
    score_stderr: float
    goals_for: float  # per game
    goals_against: float  # per game

    def as_metrics(self, opponent: str) -> dict[str, float]:
        """`eval/<opponent>/score|win|draw|loss|goals_for|goals_against`."""
        n = max(self.games, 1)
        return {
            M.eval_metric(opponent, "score"): self.score,
            M.eval_metric(opponent, "win"): self.wins / n,
            M.eval_metric(opponent, "draw"): self.draws / n,
            M.eval_metric(opponent, "loss"): self.losses / n,
            M.eval_metric(opponent, "goals_for"): self.goals_for,
            M.eval_metric(opponent, "goals_against"): self.goals_against,
        }


def summarise(goals_for: np.ndarray, goals_against: np.ndarray) -> EvalResult:
    """An `EvalResult` from per-game goals [G] of each side (the statistics of
    `football_env.results.summarise`, with the evaluated side as home)."""
    summary = summarise_scores(np.stack([goals_for, goals_against], axis=-1))
    return EvalResult(
        games=summary.games,
        wins=summary.wins,
        draws=summary.draws,
        losses=summary.losses,
        score=summary.mean_outcome,
        score_stderr=summary.outcome_stderr,
        goals_for=summary.home_goals_per_game,
        goals_against=summary.away_goals_per_game,
    )


def evaluate(
    team: Policy | str,
    opponent: Policy | str,
    *,
    games: int,
    team_size: int | None = None,
    params: EnvParams | None = None,
    seed: int = 0,
    deterministic: bool = False,
) -> EvalResult:
    """Play `games` full episodes of `team` (home) against `opponent` (away).

    Each side is a `Policy` (sampling its actions unless `deterministic`) or a handcrafted
    team name (`random`, `naive`, `teamwork`). Give `team_size` for n-vs-n, or full `params`.
    """
    if params is None:
        if team_size is None:
            raise ValueError("give team_size or params")
        params = EnvParams.for_team_size(team_size)
    params = params.replace(shaping=False)
    env = VectorFootballEnv(games, params, seed=seed, copy=False)
    players = [
        make_player(
            who,
            params=params,
            team=side,
            num_games=games,
            seed=seed + 7 * side,
            deterministic=deterministic,
        )
        for side, who in ((HOME, team), (AWAY, opponent))
    ]
    out = env.reset(seed=seed)
    starts = np.ones(games, dtype=bool)
    for _ in range(params.episode_length):
        actions = [players[side].act(out.obs[side], starts) for side in (HOME, AWAY)]
        out = env.step(actions[HOME], actions[AWAY])
        starts = out.done
    final = out.final_score  # every game ended with this step
    return summarise(final[:, HOME].astype(float), final[:, AWAY].astype(float))
