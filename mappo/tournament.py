"""Round-robin tournaments between bots and trained policies, with the analysis statistics.

    specs = [parse_team(t) for t in ("random", "naive", "league=outputs/run@nearest3")]
    result = run_tournament([load_contestant(s) for s in specs],
                            params=EnvParams.for_team_size(11), games=500, batch=250, seed=0)
    result.record("league", "naive").outcomes      # [500] win 1 / draw 0.5 / loss 0

Teams are written `[label=]source[@nearestK]`: `source` is a handcrafted team (`random`,
`naive`, `teamwork`; on the RoboCup server also `rcss_naive`, the rcss naive team that the
server env plays from its own messages, `mappo.players.RCSS_TEAMS`) or a checkpoint file or
folder (a training run's output folder means its `checkpoints/`); the label names the team in
every table (default: the whole text); `@nearestK`
shows the team only the K other players nearest the ball (`mappo.observation_filter`). On
the Hydra command line `=` inside a list needs quotes, so `label:source` means the same.
A checkpoint plays at the tournament's team size whatever size it was trained at (the
attention networks take any number of players).

Every pair of teams plays `games` games (teams never play themselves), each team home in half
of them (with an odd number, the label that sorts first is home once more). Each side's games
run in chunks of at most `batch` games, one batch of `play_match` each; a chunk's env and
players are seeded from (seed, home label, away label, chunk number), so a pairing's games do
not depend on the other teams, the team order or `workers`. With `workers > 0` the chunks run
as Ray tasks (one CPU each, at most `workers` at a time) on the cluster that
`mappo.distributed.connect` joins or starts; with 0 they run here.

While a chunk plays, each side's `team_metrics.step_metrics` and `heatmaps.position_counts`
are reduced every step in its canonical frame (it attacks +x): what comes back per game is a
final score and one mean per metric, per team the position counts. On the RoboCup server
(`simulator.name == "rcss"`) they are reduced from the trainer's true state, mapped onto
football_env's pitch (`RCSSVectorEnv.state`: x · 50 / 52.5, y · 35 / 34, so distances are
in football_env's units), and the actions as played (`rcss_naive`'s: the `[move, rotate]`
equivalents of its commands); every game of a chunk runs its own server.
"""

from __future__ import annotations

import logging
import re
import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from football_env import core
from football_env.params import AWAY, HOME, EnvParams
from football_env.state import EnvState
from football_env.teams import TEAM_REGISTRY
from mappo.analysis.heatmaps import PositionCounts
from mappo.analysis.team_metrics import MetricSums, step_metrics
from mappo.checkpoint import load_policy
from mappo.evaluation import play_match
from mappo.networks.policy import Policy
from mappo.observation_filter import ObservationFilter, nearest_to_ball
from mappo.players import RCSS_TEAMS, SERVER_ONLY, rcss_script
from mappo.simulator import SimulatorConfig

log = logging.getLogger(__name__)

_LABEL_SEPARATORS = ("=", ":")
_NEAREST = re.compile(r"^(?P<source>.*)@nearest(?P<k>\d+)$")


class TeamError(ValueError):
    """A team entry that names no handcrafted team and no checkpoint, or a bad option."""


@dataclass(frozen=True)
class TeamSpec:
    """One entry of a tournament's `teams`, as written."""

    label: str
    source: str  # a handcrafted team name or a checkpoint path
    nearest: int | None = None  # show only this many other players (nearest the ball)

    @property
    def is_bot(self) -> bool:
        """A handcrafted team (football_env's or `RCSS_TEAMS`), not a checkpoint."""
        return self.source in TEAM_REGISTRY or self.source in RCSS_TEAMS


def parse_team(text: str) -> TeamSpec:
    """`[label=]source[@nearestK]` (or `label:source`): "naive" -> TeamSpec("naive", "naive"),
    "league=runs/a@nearest3" -> TeamSpec("league", "runs/a", 3)."""
    entry = text.strip()
    cuts = [i for i in (entry.find(sep) for sep in _LABEL_SEPARATORS) if i >= 0]
    label, rest = (entry[: min(cuts)], entry[min(cuts) + 1 :]) if cuts else (None, entry)
    match = _NEAREST.match(rest)
    source, nearest = (match["source"], int(match["k"])) if match else (rest, None)
    if label is not None and not label.strip():
        raise TeamError(f"team {text!r}: the label before {entry[min(cuts)]!r} is empty")
    if not source:
        raise TeamError(f"team {text!r} names no team or checkpoint")
    return TeamSpec(label=entry if label is None else label.strip(), source=source, nearest=nearest)


@dataclass(frozen=True)
class Contestant:
    """A team ready to play: a bot name or a restored policy."""

    label: str
    who: Policy | str
    nearest: int | None = None
    trained_on: EnvParams | None = None  # a checkpoint's training env, when it recorded one


def load_contestant(spec: TeamSpec) -> Contestant:
    """The bot or the checkpoint's policy of `spec`; `TeamError` or `CheckpointError`."""
    check_source(spec)
    if spec.is_bot:
        return Contestant(spec.label, spec.source, spec.nearest)
    path = Path(spec.source)
    if path.is_dir() and (path / "checkpoints").is_dir():
        path = path / "checkpoints"  # a training run's output folder
    trained = load_policy(path)
    if trained.env is not None:
        log.info(
            "%s: %s (iteration %d), trained at %dv%d",
            spec.label,
            trained.path,
            trained.iteration,
            *trained.env.team_sizes,
        )
    return Contestant(spec.label, trained.policy, spec.nearest, trained.env)


def check_source(spec: TeamSpec) -> None:
    """A handcrafted team or an existing path (whether it holds a checkpoint is checked when
    it is loaded); `TeamError` otherwise."""
    if not spec.is_bot and not Path(spec.source).exists():
        raise TeamError(
            f"team {spec.label!r}: {spec.source!r} is not one of the handcrafted teams "
            f"{[*TEAM_REGISTRY, *RCSS_TEAMS]} and no checkpoint file or folder exists there"
        )


def check_simulator(spec: TeamSpec, simulator: SimulatorConfig | None) -> None:
    """`TeamError` for a server-only team (`rcss_naive`) off the server."""
    if rcss_script(spec.source) is not None and not _on_server(simulator):
        raise TeamError(f"team {spec.label!r}: {SERVER_ONLY}")


def _on_server(simulator: SimulatorConfig | None) -> bool:
    return simulator is not None and simulator.name == "rcss"


def check_labels(labels: Sequence[str]) -> None:
    """At least two teams, each label once."""
    if len(labels) < 2:
        raise TeamError(f"a tournament needs at least two teams, got {list(labels)}")
    seen = set()
    for label in labels:
        if label in seen:
            raise TeamError(f"team label {label!r} appears twice; give each team its own label")
        seen.add(label)


# -- the schedule --------------------------------------------------------------------------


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
        )


@dataclass(frozen=True)
class TournamentResult:
    labels: tuple[str, ...]
    params: EnvParams
    records: dict[tuple[str, str], SideRecord]  # (team, opponent) for every ordered pair

    def record(self, team: str, opponent: str) -> SideRecord:
        return self.records[team, opponent]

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
    simulator: SimulatorConfig | None = None,
) -> tuple[SideRecord, SideRecord]:
    """Play `chunk` between the pair's `first` and `second` teams on `simulator` (None:
    football_env); their records, in that order. `progress` hears the games' share played
    after every step."""
    home, away = (first, second) if chunk.first_home else (second, first)
    stats = [SideStats(params=params, side=side, num_games=chunk.games) for side in (HOME, AWAY)]
    per_step = chunk.games / params.episode_length

    def on_step(state: EnvState, actions: tuple[np.ndarray, np.ndarray]) -> None:
        for side in (HOME, AWAY):
            stats[side].update(state, actions[side])
        if progress is not None:
            progress(per_step)

    final = play_match(
        home.who,
        away.who,
        params=params,
        games=chunk.games,
        seed=chunk.seed,
        deterministic=deterministic,
        filters=(_observation_filter(home), _observation_filter(away)),
        on_step=on_step,
        simulator=simulator,
    )  # [G, 2] home, away
    records = [
        SideRecord(
            goals=final if side == HOME else final[:, ::-1].copy(),
            metrics=stats[side].sums.game_means(),
            positions=stats[side].positions.counts,
        )
        for side in (HOME, AWAY)
    ]
    return (records[HOME], records[AWAY]) if chunk.first_home else (records[AWAY], records[HOME])


def run_tournament(
    contestants: Sequence[Contestant],
    *,
    params: EnvParams,
    games: int,
    batch: int,
    seed: int = 0,
    deterministic: bool = False,
    workers: int = 0,
    address: str | None = None,
    progress: bool = False,
    simulator: SimulatorConfig | None = None,
) -> TournamentResult:
    """Every pair of `contestants` plays `games` games (see the module docstring) on
    `simulator` (None: football_env).

    `workers > 0` runs the chunks as Ray tasks (`address`: None starts an embedded cluster,
    "auto" joins a running one); `progress` shows a bar with an ETA on stderr.
    """
    labels = tuple(c.label for c in contestants)
    check_labels(labels)
    for c in contestants:
        if isinstance(c.who, str):
            check_simulator(TeamSpec(c.label, c.who), simulator)
    if games < 1 or batch < 1:
        raise ValueError(f"games and batch must be >= 1, got {games} and {batch}")
    if params.team_sizes[HOME] != params.team_sizes[AWAY]:
        raise ValueError(f"tournament teams play n vs n, got team sizes {params.team_sizes}")
    chunks = schedule(labels, games=games, batch=batch, seed=seed)
    total = games * len(labels) * (len(labels) - 1) // 2
    bar_format = "{l_bar}{bar}| {n:.0f}/{total:.0f} games [{elapsed}<{remaining}]"
    with tqdm(total=total, disable=not progress, bar_format=bar_format, leave=False) as bar:
        if workers > 0:
            played = dict(
                _play_on_ray(
                    chunks,
                    contestants,
                    params=params,
                    deterministic=deterministic,
                    workers=workers,
                    address=address,
                    done=bar.update,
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


def _play_on_ray(
    chunks: Sequence[Chunk],
    contestants: Sequence[Contestant],
    *,
    params: EnvParams,
    deterministic: bool,
    workers: int,
    address: str | None,
    done: Callable[[float], object],
    simulator: SimulatorConfig | None = None,
) -> Iterator[tuple[Chunk, tuple[SideRecord, SideRecord]]]:
    """(chunk, records) as Ray tasks finish, at most `workers` in flight; each contestant is
    put in the object store once."""
    import ray

    from mappo.distributed.config import RaySystemConfig
    from mappo.distributed.session import connect

    started = connect(RaySystemConfig(address=address, num_workers=workers))
    try:
        # Ray's stubs type keyword-only tasks loosely
        task: Any = ray.remote(num_cpus=1)(play_chunk)  # type: ignore[arg-type]
        teams = [ray.put(c) for c in contestants]
        waiting, running = list(chunks), dict[Any, Chunk]()
        while waiting or running:
            while waiting and len(running) < workers:
                chunk = waiting.pop(0)
                first, second = (teams[i] for i in chunk.pair)
                ref = task.remote(
                    first,
                    second,
                    chunk,
                    params=params,
                    deterministic=deterministic,
                    simulator=simulator,
                )
                running[ref] = chunk
            finished, _ = ray.wait(list(running), num_returns=1)
            for ref in finished:
                chunk = running.pop(ref)
                yield chunk, ray.get(ref)
                done(chunk.games)
    finally:
        if started:
            ray.shutdown()
