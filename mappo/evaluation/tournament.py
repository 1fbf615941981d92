"""Round-robin tournaments between bots and trained policies, with the analysis statistics.

    specs = [parse_team(t) for t in ("random", "naive", "league=outputs/run@nearest3")]
    result = run_tournament([load_contestant(s) for s in specs],
                            params=EnvParams.for_team_size(11), games=500, batch=250, seed=0)
    result.record("league", "naive").outcomes      # [500] win 1 / draw 0.5 / loss 0

Teams are written `[label=]source[@nearestK]`: a handcrafted team or a checkpoint, parsed,
checked and loaded by `mappo.evaluation.contestants` (its docstring has the details).

Every pair of teams plays `games` games (teams never play themselves), each team home in half
of them (with an odd number, the label that sorts first is home once more). Each side's games
run in chunks of at most `batch` games, one batch of `play_match` each; a chunk's env and
players are seeded from (seed, home label, away label, chunk number), so a pairing's games do
not depend on the other teams, the team order or where they run: here, or wherever a
`dispatch` sends them (`mappo.distributed.tournament.RayChunks`: Ray tasks).

While a chunk plays, each side's `team_metrics.step_metrics` and `heatmaps.position_counts`
are reduced every step in its canonical frame (it attacks +x): what comes back per game is a
final score and one mean per metric, per team the position counts. On the RoboCup server
(`simulator.on_server`) they are reduced from the trainer's true state, mapped onto
football_env's pitch (`RCSSVectorEnv.state`: x · 50 / 52.5, y · 35 / 34, so distances are
in football_env's units), and the actions as played (`rcss_naive`'s: the `[move, rotate]`
equivalents of its commands); every game of a chunk runs its own server.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from tqdm import tqdm

from football_env import core
from football_env.params import AWAY, HOME, EnvParams
from football_env.state import EnvState
from mappo.config.simulator import FOOTBALL_ENV, SimulatorConfig
from mappo.evaluation.contestants import Contestant, check_contestant, check_labels
from mappo.evaluation.filters import ObservationFilter, nearest_to_ball
from mappo.evaluation.games import MAX_REPLAYS, ServerFaultError, play_match, replay_seed
from mappo.evaluation.positions import PositionCounts
from mappo.evaluation.team_metrics import MetricSums, step_metrics

# -- the schedule --------------------------------------------------------------------------


class Dispatch(Protocol):
    """Runs `play(first, second, chunk, **kwargs)` for every chunk somewhere else and yields
    (chunk, result) as they finish (`mappo.distributed.tournament.RayChunks`)."""

    def __call__(
        self,
        play: Callable[..., Any],
        chunks: Sequence[Chunk],
        contestants: Sequence[Contestant],
        *,
        pair: Callable[[Chunk], tuple[int, int]],
        done: Callable[[Chunk], object],
        **kwargs: Any,
    ) -> Iterator[tuple[Chunk, Any]]: ...


@dataclass(frozen=True)
class Chunk:
    """Games of one pairing with the same side assignment, played as one batch."""

    pair: tuple[int, int]  # team indices, first < second
    first_home: bool  # the pair's first team plays home
    index: int  # chunk number within (pair, side)
    games: int
    seed: int


def chunk_seed(*, seed: int, home: str, away: str, index: int) -> int:
    """A 32-bit seed from the tournament seed, the labels of both sides and the chunk."""
    words = [seed, zlib.crc32(home.encode()), zlib.crc32(away.encode()), index]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def schedule(labels: Sequence[str], *, games: int, batch: int, seed: int) -> list[Chunk]:
    """Every pairing's chunks, each side's games cut into chunks of at most `batch` games:
    the team whose label sorts first is home in ceil(games / 2) games, the other in the rest."""
    chunks = []
    for first in range(len(labels)):
        for second in range(first + 1, len(labels)):
            more, less = (games + 1) // 2, games // 2  # home games of the leading label, other
            if labels[first] > labels[second]:
                more, less = less, more
            for first_home, side_games in ((True, more), (False, less)):
                home, away = (first, second) if first_home else (second, first)
                for index, start in enumerate(range(0, side_games, batch)):
                    chunk_games = min(batch, side_games - start)
                    s = chunk_seed(seed=seed, home=labels[home], away=labels[away], index=index)
                    chunks.append(Chunk((first, second), first_home, index, chunk_games, s))
    return chunks


# -- records -------------------------------------------------------------------------------


@dataclass(frozen=True)
class SideRecord:
    """What one team did in its games against one opponent."""

    goals: np.ndarray  # [G, 2] int: goals (for, against) per game
    metrics: np.ndarray  # [G, K] per-game means of `team_metrics.STEP_METRICS`
    positions: np.ndarray  # [N, nx, ny] int: position counts per shirt, canonical frame
    voided: int = 0  # games cut short by server faults: their chunk was replayed

    @property
    def games(self) -> int:
        return len(self.goals)

    @property
    def outcomes(self) -> np.ndarray:
        """[G] win 1, draw 0.5, loss 0."""
        return core.outcome(self.goals)[:, 0]

    @staticmethod
    def join(parts: Sequence[SideRecord]) -> SideRecord:
        return SideRecord(
            goals=np.concatenate([p.goals for p in parts]),
            metrics=np.concatenate([p.metrics for p in parts]),
            positions=np.sum([p.positions for p in parts], axis=0),
            voided=sum(p.voided for p in parts),
        )


@dataclass(frozen=True)
class TournamentResult:
    labels: tuple[str, ...]
    params: EnvParams
    records: dict[tuple[str, str], SideRecord]  # (team, opponent) for every ordered pair

    def record(self, team: str, opponent: str) -> SideRecord:
        return self.records[team, opponent]

    @property
    def voided(self) -> int:
        """Games cut short by server faults over the whole tournament (each replayed)."""
        return sum(r.voided for (a, b), r in self.records.items() if a < b)

    def opponents(self, team: str) -> list[str]:
        return [label for label in self.labels if label != team]

    def positions(self, team: str) -> np.ndarray:
        """[N, nx, ny] position counts of `team` over its games against every opponent."""
        counts: np.ndarray = np.sum(
            [self.records[team, o].positions for o in self.opponents(team)], axis=0
        )
        return counts


# -- playing -------------------------------------------------------------------------------


def to_canonical(points: np.ndarray, side: int) -> np.ndarray:
    """World points [..., 2] in `side`'s canonical frame: the away team's is rotated by pi."""
    return points if side == HOME else -points


class SideStats:
    """The per-step reductions of one side of a batch of games (a `StepHook` part)."""

    def __init__(self, *, params: EnvParams, side: int, num_games: int) -> None:
        self.params, self.side = params, side
        self.players = params.team_slice(side)
        self.own_goal = np.array([-params.half_length, 0.0])  # canonical frame
        self.sums = MetricSums(num_games)
        self.positions = PositionCounts(team_size=params.team_sizes[side], params=params)

    def update(self, state: EnvState, actions: np.ndarray) -> None:
        """`state` before the step (world frame), the side's actions [B, N, 2]."""
        pos = to_canonical(state.pos[:, self.players], self.side)  # [B, N, 2]
        ball = to_canonical(state.ball_pos, self.side)  # [B, 2]
        self.sums.add(step_metrics(pos=pos, ball=ball, actions=actions, own_goal=self.own_goal))
        self.positions.add(pos)


def _observation_filter(contestant: Contestant) -> ObservationFilter | None:
    return None if contestant.nearest is None else nearest_to_ball(contestant.nearest)


def play_chunk(
    first: Contestant,
    second: Contestant,
    chunk: Chunk,
    *,
    params: EnvParams,
    deterministic: bool = False,
    progress: Callable[[float], None] | None = None,
    simulator: SimulatorConfig = FOOTBALL_ENV,
) -> tuple[SideRecord, SideRecord]:
    """Play `chunk` between the pair's `first` and `second` teams on `simulator`; their
    records, in that order. `progress` hears the games' share played after every step. A
    chunk in which a server fault cut a game short is played again from the next replay seed
    (its statistics are of whole games only; `SideRecord.voided` counts the void games); a
    `ServerFaultError` when that keeps happening."""
    home, away = (first, second) if chunk.first_home else (second, first)
    voided = 0
    for attempt in range(MAX_REPLAYS + 1):
        final, void, stats = _play_once(
            home,
            away,
            chunk.games,
            seed=replay_seed(chunk.seed, attempt),
            params=params,
            deterministic=deterministic,
            progress=progress if attempt == 0 else None,
            simulator=simulator,
        )
        voided += int(void.sum())
        if not void.any():
            break
    else:
        raise ServerFaultError(
            f"{home.label} vs {away.label}: server faults cut games short in "
            f"{MAX_REPLAYS + 1} attempts at chunk {chunk.index}; no result"
        )
    records = [
        SideRecord(
            goals=final if side == HOME else final[:, ::-1].copy(),
            metrics=stats[side].sums.game_means(),
            positions=stats[side].positions.counts,
            voided=voided,
        )
        for side in (HOME, AWAY)
    ]
    return (records[HOME], records[AWAY]) if chunk.first_home else (records[AWAY], records[HOME])


def _play_once(
    home: Contestant,
    away: Contestant,
    games: int,
    *,
    seed: int,
    params: EnvParams,
    deterministic: bool,
    progress: Callable[[float], None] | None,
    simulator: SimulatorConfig,
) -> tuple[np.ndarray, np.ndarray, list[SideStats]]:
    """One batch of `games`: final scores [G, 2] (home, away), void games [G], each side's
    per-step statistics."""
    stats = [SideStats(params=params, side=side, num_games=games) for side in (HOME, AWAY)]
    per_step = games / params.episode_length

    def on_step(state: EnvState, actions: tuple[np.ndarray, np.ndarray]) -> None:
        for side in (HOME, AWAY):
            stats[side].update(state, actions[side])
        if progress is not None:
            progress(per_step)

    final, void = play_match(
        home.who,
        away.who,
        params=params,
        games=games,
        seed=seed,
        deterministic=deterministic,
        filters=(_observation_filter(home), _observation_filter(away)),
        on_step=on_step,
        simulator=simulator,
    )
    return final, void, stats


def run_tournament(
    contestants: Sequence[Contestant],
    *,
    params: EnvParams,
    games: int,
    batch: int,
    seed: int = 0,
    deterministic: bool = False,
    dispatch: Dispatch | None = None,
    progress: bool = False,
    simulator: SimulatorConfig = FOOTBALL_ENV,
) -> TournamentResult:
    """Every pair of `contestants` plays `games` games (see the module docstring) on
    `simulator`.

    `dispatch` runs the chunks elsewhere (None: one after another here); `progress` shows a
    bar with an ETA on stderr.
    """
    labels = tuple(c.label for c in contestants)
    check_labels(labels)
    for c in contestants:
        check_contestant(c, simulator)
    if games < 1 or batch < 1:
        raise ValueError(f"games and batch must be >= 1, got {games} and {batch}")
    if params.team_sizes[HOME] != params.team_sizes[AWAY]:
        raise ValueError(f"tournament teams play n vs n, got team sizes {params.team_sizes}")
    chunks = schedule(labels, games=games, batch=batch, seed=seed)
    total = games * len(labels) * (len(labels) - 1) // 2
    bar_format = "{l_bar}{bar}| {n:.0f}/{total:.0f} games [{elapsed}<{remaining}]"
    with tqdm(total=total, disable=not progress, bar_format=bar_format, leave=False) as bar:
        if dispatch is not None:
            played = dict(
                dispatch(
                    play_chunk,
                    chunks,
                    contestants,
                    pair=lambda chunk: chunk.pair,
                    done=lambda chunk: bar.update(chunk.games),
                    params=params,
                    deterministic=deterministic,
                    simulator=simulator,
                )
            )
        else:
            played = {
                chunk: play_chunk(
                    contestants[chunk.pair[0]],
                    contestants[chunk.pair[1]],
                    chunk,
                    params=params,
                    deterministic=deterministic,
                    progress=bar.update,
                    simulator=simulator,
                )
                for chunk in chunks
            }
    records: dict[tuple[str, str], SideRecord] = {}
    pairs = dict.fromkeys(chunk.pair for chunk in chunks)
    for first, second in pairs:
        parts = [played[c] for c in chunks if c.pair == (first, second)]  # schedule order
        records[labels[first], labels[second]] = SideRecord.join([p[0] for p in parts])
        records[labels[second], labels[first]] = SideRecord.join([p[1] for p in parts])
    return TournamentResult(labels=labels, params=params, records=records)
