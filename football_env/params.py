"""Constants of the simulator (`EnvParams`) and the layout of what agents see.

All lengths are in pitch units (the pitch is 100 x 70), all times in steps. The numbers follow
the paper's public environment; `football_env.kernels` applies them, one helper per phase of a
step, and README.md ("The simulator") tabulates them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np

from football_env.server_model import SERVER_MODEL

MAX_TEAM_SIZE = 11
HOME, AWAY = 0, 1
TEAM_NAMES = ("home", "away")

SpawnMode = Literal["formation", "random"]
BallSpawn = Literal["random", "centre"]
Physics = Literal["paper", "rcss"]
PHYSICS: tuple[Physics, ...] = ("paper", "rcss")
KickAim = Literal["ahead", "goal"]
KICK_AIMS: tuple[KickAim, ...] = ("ahead", "goal")

# The 11-a-side kick-off formation of the left (home) team: GK, four defenders, three
# midfielders, three attackers. The right team is this mirrored through the centre spot.
FORMATION_11 = np.array(
    [
        (-49.5, 0.0),
        (-33.0, -24.75),
        (-33.0, -8.25),
        (-33.0, 8.25),
        (-33.0, 24.75),
        (-22.0, 0.0),
        (-22.0, -22.0),
        (-22.0, 22.0),
        (-11.0, 0.0),
        (-11.0, -22.0),
        (-11.0, 22.0),
    ],
    dtype=np.float64,
)  # [11, 2]

# Feature scales of the observation (documented per feature in `football_env.observation`).
LENGTH_SCALE = 50.0  # egocentric offsets and absolute x are divided by this
WIDTH_SCALE = 35.0  # absolute y is divided by this
BALL_SPEED_SCALE = 5.0
PLAYER_SPEED_SCALE = 2.0

# Sizes of the last axis of each observation entry (the contract shared with rcss_bridge).
F_SELF = 9  # x, y, cos h, sin h, last move, last rotate, start x, start y, time remaining
F_BALL = 5  # visible, ego x, ego y, ego vx, ego vy
F_ENTITY = 8  # ego x, ego y, cos/sin relative heading, ego vx, ego vy, last move, last rotate
F_GLOBAL_BALL = 5  # x, y, vx, vy, time remaining
F_GLOBAL_ENTITY = 10  # x, y, cos h, sin h, vx, vy, start x, start y, last move, last rotate

# rcssserver's pitch (football_env.server_model): length, width, goal width, in metres
RCSS_PITCH = (SERVER_MODEL.pitch_length, SERVER_MODEL.pitch_width, SERVER_MODEL.goal_width)
PITCH_FIELDS = ("pitch_length", "pitch_width", "goal_width")  # of EnvParams, as in RCSS_PITCH


@dataclass(frozen=True)
class EnvParams:
    """Everything that stays fixed while games are played.

    `team_sizes` is (home, away); each side has 1 to 11 players. The home team starts on the
    left and attacks +x; the away team attacks -x. Observations of each team are given in a
    canonical frame in which that team attacks +x.
    """

    team_sizes: tuple[int, int] = (11, 11)
    episode_length: int = 400
    pitch_length: float = 100.0
    pitch_width: float = 70.0
    goal_width: float = 40.0
    radius: float = 1.0  # players and ball
    leg_length: float = 3.0  # each side of the centre, perpendicular to the heading
    body_push: float = 0.6
    kick_speed: float = 4.0
    max_ball_speed: float = 5.0
    friction: float = 0.9
    stop_speed: float = 0.01
    wall_damping: float = 0.6
    move_speed: float = 2.0
    turn_speed: float = 0.4  # radians per step at |rotate| = 1
    spawn: SpawnMode = "formation"
    spawn_noise: float = 5.5
    ball_spawn: BallSpawn = "random"
    ball_spawn_margin: float = 5.0
    shaping: bool = True
    goal_reward: float = 1.0
    ball_reward_weight: float = 0.1  # times ball velocity towards the opponents' goal
    player_reward_weight: float = 0.05  # times own velocity towards the ball
    # "paper": the rules above; "rcss": rcssserver 19's players, ball and pitch
    # (`football_env.server_model`), whose constants replace the physics fields above
    physics: Physics = "paper"
    rcss_noise: float = 1.0  # "rcss": scale of the server's random terms (0: none)
    # "rcss" and the server: where the kick of a [move, rotate] action sends the ball when it
    # is kickable: "ahead" (where the player faces) or "goal" (the opponents' goal centre, as
    # rcss_naive kicks); "paper" physics has no kick command (the ball bounces off bodies)
    kick_aim: KickAim = "ahead"

    def __post_init__(self) -> None:
        sizes = tuple(self.team_sizes)
        if len(sizes) != 2:
            raise ValueError(f"team_sizes must be (home, away), got {self.team_sizes!r}")
        for name, size in zip(TEAM_NAMES, sizes, strict=True):
            if isinstance(size, bool) or not isinstance(size, int | np.integer):
                raise TypeError(f"team_sizes[{name}] must be an int, got {size!r}")
            if not 1 <= size <= MAX_TEAM_SIZE:
                raise ValueError(
                    f"team_sizes[{name}] = {size} is outside 1..{MAX_TEAM_SIZE} players per side"
                )
        object.__setattr__(self, "team_sizes", (int(sizes[0]), int(sizes[1])))
        if self.episode_length < 1:
            raise ValueError(f"episode_length must be >= 1, got {self.episode_length}")
        if self.spawn not in ("formation", "random"):
            raise ValueError(f"spawn must be 'formation' or 'random', got {self.spawn!r}")
        if self.ball_spawn not in ("random", "centre"):
            raise ValueError(f"ball_spawn must be 'random' or 'centre', got {self.ball_spawn!r}")
        if not 0.0 < self.goal_width <= self.pitch_width:
            raise ValueError(f"goal_width must be in (0, pitch_width], got {self.goal_width}")
        if self.physics not in PHYSICS:
            raise ValueError(f"physics must be one of {PHYSICS}, got {self.physics!r}")
        if self.physics == "rcss":
            pitch = (self.pitch_length, self.pitch_width, self.goal_width)
            if pitch != RCSS_PITCH:
                raise ValueError(
                    f"physics 'rcss' plays on the server's pitch: pitch_length, pitch_width, "
                    f"goal_width = {RCSS_PITCH}, got {pitch} (EnvParams.rcss and the env "
                    "options 2v2_rcss, 11v11_rcss set them)"
                )
        if not self.rcss_noise >= 0.0:
            raise ValueError(f"rcss_noise must be >= 0, got {self.rcss_noise}")
        if self.kick_aim not in KICK_AIMS:
            raise ValueError(f"kick_aim must be one of {KICK_AIMS}, got {self.kick_aim!r}")
        if self.kick_aim != "ahead" and self.physics != "rcss":
            raise ValueError(
                f"kick_aim {self.kick_aim!r} aims the server's kick command: it needs "
                "physics 'rcss' (the env options 2v2_rcss, 11v11_rcss), also for games on "
                "the server; the paper's physics has no kick"
            )

    def __hash__(self) -> int:
        # Params key several caches on the hot path; hash the fields once.
        cached: int | None = self.__dict__.get("_hash")
        if cached is None:
            cached = hash(dataclasses.astuple(self))
            object.__setattr__(self, "_hash", cached)
        return cached

    @classmethod
    def for_team_size(cls, team_size: int, **overrides: object) -> EnvParams:
        """Params for an n-vs-n game."""
        return cls(team_sizes=(team_size, team_size), **overrides)  # type: ignore[arg-type]

    @classmethod
    def rcss(cls, team_size: int, **overrides: object) -> EnvParams:
        """Params for an n-vs-n game in the server's physics (`physics="rcss"`)."""
        pitch = dict(zip(PITCH_FIELDS, RCSS_PITCH, strict=True))
        return cls.for_team_size(team_size, physics="rcss", **{**pitch, **overrides})

    def under(
        self, *, physics: Physics | None = None, kick_aim: KickAim | None = None
    ) -> EnvParams:
        """These params under other rules (None keeps one): a game going to `physics` "rcss"
        from the paper's pitch moves to the server's (the only one it allows), and back."""
        changes: dict[str, object] = {}
        if physics is not None and physics != self.physics:
            pitch = tuple(getattr(self, name) for name in PITCH_FIELDS)
            paper = tuple(getattr(EnvParams, name) for name in PITCH_FIELDS)
            old, new = (paper, RCSS_PITCH) if physics == "rcss" else (RCSS_PITCH, paper)
            if pitch == old:
                changes.update(zip(PITCH_FIELDS, new, strict=True))
            changes["physics"] = physics
        if kick_aim is not None:
            changes["kick_aim"] = kick_aim
        return self.replace(**changes) if changes else self

    def replace(self, **changes: object) -> EnvParams:
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    @property
    def num_players(self) -> int:
        return self.team_sizes[0] + self.team_sizes[1]

    @property
    def half_length(self) -> float:
        return self.pitch_length / 2

    @property
    def half_width(self) -> float:
        return self.pitch_width / 2

    def team_slice(self, team: int) -> slice:
        """Indices of `team`'s players on the player axis of the state."""
        home = self.team_sizes[0]
        return slice(0, home) if team == HOME else slice(home, home + self.team_sizes[1])
