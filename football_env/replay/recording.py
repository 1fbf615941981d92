"""Match recordings: one game's positions, headings, ball and score per step, in a small file.

    recording = record_match(params, home_team, away_team, seed=0)    # play and record
    recording.save("outputs/match.npz")                                 # ~97 kB for 11v11
    recording = MatchRecording.load("outputs/match.npz")
    frames = render_recording(recording)          # football_env.replay.render: MP4/GIF frames
    write_viewer(recording, "outputs/match.html")  # football_env.replay.viewer: an HTML replay

`record_match` plays game `game` of `core.reset(params, num_games, seed)` with the teams
deciding for the whole batch, so it replays exactly that game of a batched evaluation. A
`Recorder` records one game of any loop that steps an `EnvState`. Frame k of a recording is
step `start_step + k` of one episode: frame 0 is the kick-off of a recorded match.

The file is a NumPy `.npz` archive (compressed, read with `allow_pickle=False`):

| entry      | shape        | dtype   | holds                                               |
|------------|--------------|---------|-----------------------------------------------------|
| `meta`     | `[]`         | unicode | JSON: format tag, version, params, team names, seed |
| `pos`      | `[T+1, P, 2]`| float32 | player positions, home then away, world frame       |
| `heading`  | `[T+1, P]`   | float32 | radians, world frame                                |
| `ball_pos` | `[T+1, 2]`   | float32 | ball position                                       |
| `score`    | `[T+1, 2]`   | int32   | goals of (home, away) so far                        |

A file that is no recording, is damaged, or has a newer version raises `RecordingError` (a
`ValueError`).
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, NamedTuple, Protocol

import numpy as np

from football_env import core
from football_env.observation import Observation, observe
from football_env.params import AWAY, HOME, TEAM_NAMES, EnvParams
from football_env.state import EnvState, make_state

FORMAT: Final = "football-marl/match-recording"
VERSION: Final = 1
SUFFIX: Final = ".npz"

POSITION_DTYPE = np.float32  # 1e-5 pitch units at |x| = 50: far below a pixel
SCORE_DTYPE = np.int32
ARRAY_KEYS: Final = ("pos", "heading", "ball_pos", "score")
META_KEY: Final = "meta"


class RecordingError(ValueError):
    """A file or an array set that is not a valid match recording."""


class TeamPolicy(Protocol):
    """Anything that maps a team's observations `[B, N_team, ...]` to actions `[B, N_team, 2]`
    (the handcrafted teams of `football_env.teams`, a wrapped learned policy)."""

    def act(self, obs: Observation) -> np.ndarray: ...


class Goal(NamedTuple):
    frame: int  # the first frame with the goal on the score (its step scored it)
    team: int  # HOME or AWAY


@dataclass(frozen=True, eq=False)
class MatchRecording:
    """One game, frame by frame. Arrays are read-only; `pos` etc. are cast on creation."""

    params: EnvParams
    pos: np.ndarray  # [T+1, P, 2] float32, home players then away
    heading: np.ndarray  # [T+1, P] float32, radians
    ball_pos: np.ndarray  # [T+1, 2] float32
    score: np.ndarray  # [T+1, 2] int32, (home, away) after each step
    team_names: tuple[str, str] = TEAM_NAMES
    seed: int = 0  # the game is game `game` of core.reset(params, num_games, seed)
    num_games: int = 1
    game: int = 0
    start_step: int = 0  # the episode step of frame 0

    def __post_init__(self) -> None:
        dtypes = (POSITION_DTYPE, POSITION_DTYPE, POSITION_DTYPE, SCORE_DTYPE)
        for key, dtype in zip(ARRAY_KEYS, dtypes, strict=True):
            try:
                arr = np.array(getattr(self, key), dtype=dtype)
            except (TypeError, ValueError) as error:
                raise RecordingError(f"recording {key} is not a {dtype.__name__} array") from error
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        object.__setattr__(self, "team_names", tuple(str(n) for n in self.team_names))
        if self.pos.ndim != 3:
            raise RecordingError(f"recording pos must be [T+1, P, 2], got shape {self.pos.shape}")
        frames, players = self.pos.shape[0], self.params.num_players
        expected = {
            "pos": (frames, players, 2),
            "heading": (frames, players),
            "ball_pos": (frames, 2),
            "score": (frames, 2),
        }
        for key, shape in expected.items():
            if getattr(self, key).shape != shape:
                raise RecordingError(
                    f"recording {key} has shape {getattr(self, key).shape}, expected {shape} "
                    f"({frames} frames, {players} players)"
                )
        if frames < 1:
            raise RecordingError("a recording needs at least one frame")
        if len(self.team_names) != 2:
            raise RecordingError(f"team_names must be (home, away), got {self.team_names!r}")
        if not 0 <= self.game < self.num_games:
            raise RecordingError(f"game {self.game} is outside the batch of {self.num_games}")
        last = self.start_step + self.num_steps
        if not 0 <= self.start_step <= last <= self.params.episode_length:
            raise RecordingError(
                f"steps {self.start_step}..{last} are outside the episode "
                f"0..{self.params.episode_length}"
            )

    @property
    def num_steps(self) -> int:
        """T: the steps recorded (one frame more)."""
        return int(self.pos.shape[0]) - 1

    @property
    def goals(self) -> tuple[Goal, ...]:
        """Goals in order: the frame at which the score went up, and the scoring team."""
        gained = np.diff(self.score, axis=0)  # [T, 2]
        frames, teams = np.nonzero(gained > 0)
        return tuple(Goal(int(f) + 1, int(team)) for f, team in zip(frames, teams, strict=True))

    def state(self, frame: int) -> EnvState:
        """Frame `frame` as a one-game `EnvState` (velocities and actions zero)."""
        if not 0 <= frame <= self.num_steps:
            raise IndexError(f"frame {frame} is outside 0..{self.num_steps}")
        return make_state(
            self.params,
            pos=self.pos[frame],
            heading=self.heading[frame],
            ball_pos=self.ball_pos[frame],
            score=self.score[frame],
            t=self.start_step + frame,
        )

    def metadata(self) -> dict[str, Any]:
        """Everything but the arrays, as JSON-ready values (the file's `meta` entry)."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "params": dataclasses.asdict(self.params),
            "team_names": list(self.team_names),
            "seed": self.seed,
            "num_games": self.num_games,
            "game": self.game,
            "start_step": self.start_step,
        }

    def save(self, path: str | Path) -> Path:
        """Write the recording as a compressed `.npz` (the suffix is added if missing)."""
        path = Path(path)
        if path.suffix != SUFFIX:
            path = path.with_name(path.name + SUFFIX)
        path.parent.mkdir(parents=True, exist_ok=True)
        entries: dict[str, Any] = {key: getattr(self, key) for key in ARRAY_KEYS}
        entries[META_KEY] = np.array(json.dumps(self.metadata()))
        np.savez_compressed(path, **entries)
        return path

    @classmethod
    def load(cls, path: str | Path) -> MatchRecording:
        """Read a file written by `save`; `RecordingError` if it is not one."""
        path = Path(path)
        try:
            loaded = np.load(path, allow_pickle=False)
            if not isinstance(loaded, np.lib.npyio.NpzFile):
                raise RecordingError(f"{path} holds a single array, not a match recording")
            with loaded as archive:
                entries = {key: archive[key] for key in archive.files}
        except (zipfile.BadZipFile, EOFError, ValueError) as error:
            if isinstance(error, RecordingError):
                raise
            raise RecordingError(
                f"{path} is not a match recording: not an .npz archive that numpy reads "
                f"without pickle ({type(error).__name__})"
            ) from error
        missing = [key for key in (META_KEY, *ARRAY_KEYS) if key not in entries]
        if missing:
            raise RecordingError(f"{path} is not a match recording: it has no {missing}")
        try:
            meta = json.loads(str(entries[META_KEY]))
        except json.JSONDecodeError as error:
            raise RecordingError(f"{path} has damaged recording metadata: {error}") from error
        arrays = {key: entries[key] for key in ARRAY_KEYS}
        return cls(**_fields_from_metadata(meta, path), **arrays)


def _fields_from_metadata(meta: object, path: Path) -> dict[str, Any]:
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise RecordingError(f"{path} is not a match recording (no {FORMAT!r} format tag)")
    version = meta.get("version")
    if not isinstance(version, int) or not 1 <= version <= VERSION:
        raise RecordingError(
            f"{path} has recording version {version!r}; this code reads versions 1..{VERSION}"
        )
    try:
        fields = dict(meta["params"])
        fields["team_sizes"] = tuple(fields["team_sizes"])
        params = EnvParams(**fields)
        return {
            "params": params,
            "team_names": tuple(meta["team_names"]),
            "seed": int(meta["seed"]),
            "num_games": int(meta["num_games"]),
            "game": int(meta["game"]),
            "start_step": int(meta["start_step"]),
        }
    except (KeyError, TypeError, ValueError) as error:
        raise RecordingError(f"{path} has damaged recording metadata: {error!r}") from error


class Recorder:
    """Records game `game` of the states a loop produces, one `add` per step.

        recorder = Recorder(params, game=3, seed=seed, num_games=B)
        recorder.add(state)                   # the kick-off
        for _ in range(params.episode_length):
            state, _ = core.step(state, actions, params, auto_reset=False)
            recorder.add(state)
        recording = recorder.finish()

    The states must be consecutive steps of one episode: an auto-reset after the episode's
    last step shows the next kick-off, which raises (step with `auto_reset=False`).
    """

    def __init__(
        self,
        params: EnvParams,
        *,
        game: int = 0,
        team_names: tuple[str, str] = TEAM_NAMES,
        seed: int = 0,
        num_games: int = 1,
    ) -> None:
        self.params, self.game = params, game
        self.team_names, self.seed, self.num_games = team_names, seed, num_games
        self.frames: dict[str, list[np.ndarray]] = {key: [] for key in ARRAY_KEYS}
        self.start_step: int | None = None

    def add(self, state: EnvState) -> None:
        g = self.game
        t = int(state.t[g])
        if self.start_step is None:
            self.start_step = t
        expected = self.start_step + len(self.frames["pos"])
        if t != expected:
            raise RecordingError(
                f"game {g} is at step {t}, the recording expected step {expected}: a recording "
                "holds consecutive steps of one episode (step with auto_reset=False)"
            )
        for key, value in zip(
            ARRAY_KEYS, (state.pos, state.heading, state.ball_pos, state.score), strict=True
        ):
            self.frames[key].append(np.array(value[g]))

    def finish(self) -> MatchRecording:
        if self.start_step is None:
            raise RecordingError("nothing was recorded")
        pos, heading, ball_pos, score = (np.stack(self.frames[key]) for key in ARRAY_KEYS)
        return MatchRecording(
            self.params,
            pos=pos,
            heading=heading,
            ball_pos=ball_pos,
            score=score,
            team_names=self.team_names,
            seed=self.seed,
            num_games=self.num_games,
            game=self.game,
            start_step=self.start_step,
        )


def play_states(
    params: EnvParams,
    home: TeamPolicy,
    away: TeamPolicy,
    *,
    seed: int,
    steps: int | None = None,
    num_games: int = 1,
) -> Iterator[EnvState]:
    """Play one episode of `num_games` games; yield the kick-off state, then one per step.

    The games are `core.reset(params, num_games, seed)`; each team acts for the whole batch.
    `steps` (default: the whole episode) must lie in 1..episode_length. Each yielded state is
    a new object. Played lazily, as states are consumed.
    """
    steps = params.episode_length if steps is None else steps
    if not 1 <= steps <= params.episode_length:
        raise ValueError(f"steps must be in 1..{params.episode_length} (one episode), got {steps}")
    state = core.reset(params, num_games=num_games, seed=seed)
    actions = np.zeros((num_games, params.num_players, 2))  # [B, P, 2]
    yield state
    for _ in range(steps):
        for team, policy in ((HOME, home), (AWAY, away)):
            obs, _ = observe(state, params, team)
            actions[:, params.team_slice(team)] = policy.act(obs)
        state, _ = core.step(state, actions, params, auto_reset=False)
        yield state


def record_states(
    states: Iterable[EnvState],
    params: EnvParams,
    *,
    game: int = 0,
    team_names: tuple[str, str] = TEAM_NAMES,
    seed: int = 0,
    num_games: int = 1,
) -> MatchRecording:
    """A recording of game `game` of consecutive states (see `Recorder`)."""
    recorder = Recorder(params, game=game, team_names=team_names, seed=seed, num_games=num_games)
    for state in states:
        recorder.add(state)
    return recorder.finish()


def record_match(
    params: EnvParams,
    home: TeamPolicy,
    away: TeamPolicy,
    *,
    seed: int,
    steps: int | None = None,
    num_games: int = 1,
    game: int = 0,
    team_names: tuple[str, str] = TEAM_NAMES,
) -> MatchRecording:
    """Play `play_states` and record game `game` of the batch (kick-off plus `steps` frames)."""
    if not 0 <= game < num_games:
        raise ValueError(f"game {game} is outside the batch of {num_games} games")
    states = play_states(params, home, away, seed=seed, steps=steps, num_games=num_games)
    return record_states(
        states, params, game=game, team_names=team_names, seed=seed, num_games=num_games
    )


__all__ = [
    "FORMAT",
    "VERSION",
    "Goal",
    "MatchRecording",
    "Recorder",
    "RecordingError",
    "TeamPolicy",
    "play_states",
    "record_match",
    "record_states",
]
