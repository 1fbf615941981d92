"""Evaluation: a policy (or a bot) against an opponent over many batched games.

    result = evaluate(policy, "naive", games=100, team_size=2, seed=0)
    result.score, result.wins, result.score_stderr, result.as_metrics("naive")

Every game is played to the end of its episode; all games of a call run in one batch (on the
server, `SimulatorConfig.eval_servers` games at a time).
`play_match` is the loop underneath (also the tournament's, `mappo.evaluation.tournament`):
it returns the final scores and can filter what each side sees and watch every step:

    final = play_match("naive", policy, params=params, games=64, seed=0,
                       filters=(None, nearest_to_ball(3)), on_step=stats.update)

On the RoboCup server (`simulator=SimulatorConfig(name="rcss")`) football_env's policies and
bots play through `rcss_bridge`, and `rcss_naive` (`rcss_bridge.env.config.RCSS_TEAMS`) is
the rcss naive team, which the server env plays from its own server messages:

    result = evaluate(policy, "rcss_naive", games=4, team_size=2,
                      simulator=SimulatorConfig(name="rcss"))
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from football_env.params import AWAY, HOME, EnvParams
from football_env.results import summarise as summarise_scores
from football_env.state import EnvState
from football_env.vector_env import VectorEnv
from mappo.algorithm.players import Player, make_players
from mappo.config.simulator import FOOTBALL_ENV, SimulatorConfig, make_vector_env
from mappo.evaluation.filters import ObservationFilter
from mappo.logs import metrics as M
from mappo.networks.policy import Policy
from rcss_bridge.env.config import rcss_script

# Called once per step with the state the actions were chosen in (`VectorEnv.snapshot`:
# world frame, football_env's pitch; the server's true state mapped onto it) and the actions
# of (home, away) as played (`VectorEnv.played`; a scripted server side's: its commands'
# `[move, rotate]` equivalents).
StepHook = Callable[[EnvState, tuple[np.ndarray, np.ndarray]], None]

MAX_REPLAYS = 3  # rounds of replaying void games before the counted games fall short
REPLAY_SEED_STRIDE = 1_000_003  # replays play other games than the ones they replace
BATCH_SEED_STRIDE = 10_007  # on the server, each batch of `eval_servers` games its own seed

log = logging.getLogger(__name__)


class ServerFaultError(RuntimeError):
    """Server faults kept cutting games short: there is no result to report."""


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
    voided: int = 0  # games cut short by a server fault, replayed and not counted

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
            M.eval_metric(opponent, "voided"): float(self.voided),
        }


def summarise(goals_for: np.ndarray, goals_against: np.ndarray, *, voided: int = 0) -> EvalResult:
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
        voided=voided,
    )


class Played(NamedTuple):
    """The games of one batch: final scores [B, 2], and which were void [B] (cut short by a
    server fault: their scores are no result)."""

    final: np.ndarray
    void: np.ndarray


def play_episode(
    env: VectorEnv,
    players: tuple[Player, Player],
    *,
    seed: int,
    filters: tuple[ObservationFilter | None, ObservationFilter | None] = (None, None),
    on_step: StepHook | None = None,
) -> Played:
    """Reset `env` from `seed` and play one full episode of every game: final scores and
    the games a server fault cut short (`VecStep.truncated`: void).

    `players` are (home, away); `filters[side]`, when set, changes that side's observations
    (with its global state) before its player sees them.
    """
    out = env.reset(seed=seed)
    starts = np.ones(env.num_games, dtype=bool)  # [B]
    void = np.zeros(env.num_games, dtype=bool)
    for _ in range(env.params.episode_length):
        actions = tuple(
            players[side].act(
                out.obs[side]
                if obs_filter is None
                else obs_filter(out.obs[side], out.global_state[side]),
                starts,
            )
            for side, obs_filter in zip((HOME, AWAY), filters, strict=True)
        )
        if on_step is None:
            out = env.step(actions[HOME], actions[AWAY])
        else:
            before = env.snapshot()
            out = env.step(actions[HOME], actions[AWAY])
            on_step(before, env.played)
        starts = out.done
        void |= out.truncated
    return Played(out.final_score.copy(), void)  # every game ended with the last step


def play_match(
    home: Policy | str,
    away: Policy | str,
    *,
    params: EnvParams,
    games: int,
    seed: int = 0,
    deterministic: bool = False,
    filters: tuple[ObservationFilter | None, ObservationFilter | None] = (None, None),
    on_step: StepHook | None = None,
    simulator: SimulatorConfig = FOOTBALL_ENV,
) -> Played:
    """Final scores [games, 2] of `games` full episodes of `home` against `away`, in one batch,
    and which games were void (`play_episode`).

    Each side is a `Policy` (sampling its actions unless `deterministic`) or a handcrafted
    team name, or on the server `rcss_naive`. Shaping is switched off (it changes no game,
    only rewards). The env plays from `seed`, the side `s` player from `seed + 7 s`, on
    `simulator`.
    """
    params = params.replace(shaping=False)
    players = make_players(
        home,
        away,
        params=params,
        num_games=games,
        seed=seed,
        deterministic=deterministic,
        on_server=simulator.on_server,
        action_size=simulator.action_size,
    )  # before any server starts: `rcss_naive` off the server fails here
    env = make_vector_env(
        simulator, games, params, seed=seed, scripted=(rcss_script(home), rcss_script(away))
    )
    try:
        return play_episode(env, players, seed=seed, filters=filters, on_step=on_step)
    finally:
        env.close()


def evaluate(
    team: Policy | str,
    opponent: Policy | str,
    *,
    games: int,
    team_size: int | None = None,
    params: EnvParams | None = None,
    seed: int = 0,
    deterministic: bool = False,
    simulator: SimulatorConfig = FOOTBALL_ENV,
) -> EvalResult:
    """Play `games` full episodes of `team` (home) against `opponent` (away).

    Each side is a `Policy` (sampling its actions unless `deterministic`) or a handcrafted
    team name (`random`, `naive`, `teamwork`; on the server also `rcss_naive`). Give
    `team_size` for n-vs-n, or full `params`. The games run on `simulator` (on football_env
    all in one batch); on the server `simulator.eval_servers` at a time (one server each),
    and `rcss_naive` elsewhere is a `ValueError`. Games a server fault cut short are void
    and played again (`EvalResult.voided`), up to `MAX_REPLAYS` rounds; games still short
    after that are a `ServerFaultError` (there is no result of `games` games to report).
    """
    if params is None:
        if team_size is None:
            raise ValueError("give team_size or params")
        params = EnvParams.for_team_size(team_size)
    finals: list[np.ndarray] = []
    voided = 0
    at_once = simulator.eval_servers if simulator.on_server else games
    for index, start in enumerate(range(0, games, at_once)):
        batch_games = min(at_once, games - start)
        counted = 0
        for attempt in range(MAX_REPLAYS + 1):
            if counted == batch_games:
                break
            played = play_match(
                team,
                opponent,
                params=params,
                games=batch_games - counted,
                seed=replay_seed(seed + BATCH_SEED_STRIDE * index, attempt),
                deterministic=deterministic,
                simulator=simulator,
            )
            finals.append(played.final[~played.void])
            counted += len(finals[-1])
            voided += int(played.void.sum())
        if counted < batch_games:
            raise ServerFaultError(
                f"{label(opponent)}: server faults cut games short in {MAX_REPLAYS + 1} "
                f"rounds of {n_games(batch_games)}; {counted} of them counted, no result"
            )
    if voided:
        log.warning(
            "%s against %s cut short by server faults: void, and played again (%s counted)",
            n_games(voided),
            label(opponent),
            games,
        )
    final = np.concatenate(finals)
    return summarise(final[:, HOME].astype(float), final[:, AWAY].astype(float), voided=voided)


def n_games(n: int) -> str:
    """`1 game`, `2 games`."""
    return f"{n} game" if n == 1 else f"{n} games"


def label(team: Policy | str) -> str:
    return team if isinstance(team, str) else "a policy"


def replay_seed(seed: int, attempt: int) -> int:
    """The seed of the `attempt`-th replay of void games (0: the games themselves)."""
    return seed if attempt == 0 else seed + REPLAY_SEED_STRIDE * attempt
