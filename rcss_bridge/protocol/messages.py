"""Typed, frozen messages from rcssserver 19 (protocol versions 18 and 19).

`rcss_bridge.protocol.parse.parse_message(text)` returns one of these (its docstring maps server
text to message types). Coordinates and angles are the server's own: x from the left goal (-52.5) to
the right goal (+52.5), y positive towards the bottom touch line (the `b` flags), angles in
degrees from +x towards +y (clockwise on the monitor). Relative directions in `see` are measured
from the head (body + neck) direction; in global views `body` is global and `neck` relative to
the body.

One dataclass per message the server sends, each with its fields documented where they are
declared: the module is as long as the protocol it types (a little over 400 lines), and
splitting it would only scatter the message union `Message` across files.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal, TypeAlias, TypeVar

from rcss_bridge.protocol.playmodes import PlayMode

Side: TypeAlias = Literal["l", "r"]
Card: TypeAlias = Literal["yellow", "red"]
ParamValue: TypeAlias = int | float | str


@dataclass(frozen=True)
class InitReply:
    """A player's accepted `(init ...)`: its side, uniform number and the current play mode."""

    side: Side
    unum: int
    play_mode: PlayMode


@dataclass(frozen=True)
class CoachInit:
    """`(init ok)` for the trainer (side None) or `(init l ok)` for an online coach."""

    side: Side | None


@dataclass(frozen=True)
class Reconnect:
    """An accepted `(reconnect TEAM UNUM)`; the server does not repeat the unum."""

    side: Side
    play_mode: PlayMode


@dataclass(frozen=True)
class ServerParam:
    """Every server parameter by name (`ball_decay` -> 0.94, `game_log_dir` -> "./")."""

    params: Mapping[str, ParamValue]


@dataclass(frozen=True)
class PlayerParam:
    """The heterogeneous player parameters (`player_types` -> 18, `pt_max` -> 1, ...)."""

    params: Mapping[str, ParamValue]


@dataclass(frozen=True)
class PlayerType:
    """One heterogeneous player type (`player_speed_max`, `kickable_margin`, ...)."""

    id: int
    params: Mapping[str, ParamValue]


@dataclass(frozen=True)
class BodyCounts:
    """How many of each command the server has executed for this player so far."""

    kick: int = 0
    dash: int = 0
    turn: int = 0
    say: int = 0
    turn_neck: int = 0
    catch: int = 0
    move: int = 0
    change_view: int = 0
    change_focus: int = 0


@dataclass(frozen=True)
class ArmState:
    """The pointing arm: cycles until it may move again / until the point expires, target."""

    movable: int
    expires: int
    target_dist: float
    target_dir: float
    count: int


@dataclass(frozen=True)
class SenseBody:
    """`(sense_body T ...)`: the player's own state at the start of cycle T.

    `speed_dir` is the direction of motion relative to the head, `head_angle` the neck angle
    relative to the body. `focus_target` is `(side, unum)` of the player attended to, `collisions`
    names what the player bumped into this cycle (`"ball"`, `"player"`, `"post"`).
    """

    time: int
    view_quality: str
    view_width: str
    stamina: float
    effort: float
    stamina_capacity: float | None
    speed: float
    speed_dir: float | None
    head_angle: float = 0.0
    counts: BodyCounts = BodyCounts()
    arm: ArmState | None = None
    focus_target: tuple[Side, int] | None = None
    focus_count: int = 0
    tackle_expires: int = 0
    tackle_count: int = 0
    collisions: tuple[str, ...] = ()
    foul_charged: int = 0
    card: Card | None = None
    focus_point: tuple[float, float] | None = None


@dataclass(frozen=True)
class SeenLandmark:
    """A flag `(f c t)` or goal `(g r)`; `name` is None for the unnamed close ones `(F)`, `(G)`.

    `name` keys `protocol.landmarks.LANDMARKS`. Distance changes come only for near flags.
    """

    name: str | None
    is_goal: bool
    distance: float
    direction: float
    dist_change: float | None = None
    dir_change: float | None = None


@dataclass(frozen=True)
class SeenLine:
    """A pitch line `(l b)`: distance along the line of sight to where it meets the line, and
    the angle between sight and line (see `protocol.landmarks.line_head_direction`)."""

    name: str
    distance: float
    direction: float


@dataclass(frozen=True)
class SeenBall:
    """The ball; `in_view` is False for `(B)`, a ball felt close behind the player."""

    distance: float
    direction: float
    dist_change: float | None = None
    dir_change: float | None = None
    in_view: bool = True


@dataclass(frozen=True)
class SeenPlayer:
    """A player, as far as the server tells: `(p "Beta" 1 goalie)`, `(p "Beta")`, `(p)`, `(P)`.

    `body_dir` and `head_dir` are relative to the observer's head; `point_dir` is where the
    seen player points its arm. `tackling`/`kicking` mark the `t`/`k` flags.
    """

    team: str | None
    unum: int | None
    goalie: bool
    distance: float
    direction: float
    dist_change: float | None = None
    dir_change: float | None = None
    body_dir: float | None = None
    head_dir: float | None = None
    point_dir: float | None = None
    tackling: bool = False
    kicking: bool = False
    fouled: bool = False
    card: Card | None = None
    in_view: bool = True


@dataclass(frozen=True)
class See:
    """`(see T ...)`: what the player sees this cycle, each kind in message order."""

    time: int
    landmarks: tuple[SeenLandmark, ...]
    lines: tuple[SeenLine, ...]
    ball: SeenBall | None
    players: tuple[SeenPlayer, ...]


@dataclass(frozen=True)
class GlobalLandmark:
    """A goal in the trainer's view: `((g r) 52.5 0)`."""

    name: str
    x: float
    y: float


@dataclass(frozen=True)
class GlobalBall:
    """True ball position and velocity (per cycle), in global coordinates."""

    x: float
    y: float
    vx: float
    vy: float


@dataclass(frozen=True)
class GlobalPlayer:
    """True player state in the trainer's view: `body` global, `neck` relative to the body."""

    team: str
    unum: int
    goalie: bool
    x: float
    y: float
    vx: float
    vy: float
    body: float
    neck: float
    point_dir: float | None = None
    tackling: bool = False
    kicking: bool = False
    fouled: bool = False
    card: Card | None = None


@dataclass(frozen=True)
class SeeGlobal:
    """`(see_global T ...)` (trainer with eye on) or the reply `(ok look T ...)` (`is_look`)."""

    time: int
    landmarks: tuple[GlobalLandmark, ...]
    ball: GlobalBall | None
    players: tuple[GlobalPlayer, ...]
    is_look: bool = False


@dataclass(frozen=True)
class FullStatePlayer:
    """One player in `fullstate`: global, noise-free; `side` is the field side."""

    side: Side
    unum: int
    goalie: bool
    player_type: int
    x: float
    y: float
    vx: float
    vy: float
    body: float
    neck: float
    stamina: float
    effort: float
    recovery: float
    stamina_capacity: float | None = None
    point_dist: float | None = None
    point_dir: float | None = None
    focus_dist: float | None = None
    focus_dir: float | None = None
    tackling: bool = False
    kicking: bool = False
    fouled: bool = False
    card: Card | None = None


@dataclass(frozen=True)
class FullState:
    """`(fullstate T ...)` with `server::fullstate_l/r`: ball and all players, global, exact.

    The score is from the receiver's side (the server swaps it for a right-side player).
    `counts` are the receiver's command counts in the server's order: kick, dash, turn,
    catch, move, turn_neck, change_view, say, change_focus.
    """

    time: int
    play_mode: PlayMode
    view_quality: str
    view_width: str
    counts: tuple[int, ...]
    arm: ArmState | None
    score_own: int
    score_opp: int
    ball: GlobalBall
    players: tuple[FullStatePlayer, ...]


@dataclass(frozen=True)
class Hear:
    """`(hear ...)`: something said by the referee, a player, a coach, or the player itself.

    `sender` is `"referee"`, `"self"`, `"our"`, `"opp"`, `"player"` (trainer hearing
    `(p "Alpha" 2)`, or a player heard by direction only), or a coach name such as
    `"online_coach_left"`. `quoted` tells a free-form message (`"ping"`, the trainer's say)
    from a bare referee call (`play_on`, `goal_l_1`); `message` is None when a teammate was
    too far to be understood (`(hear T our 3)`).
    """

    time: int
    sender: str
    message: str | None
    quoted: bool = False
    direction: float | None = None
    team: str | None = None
    unum: int | None = None


@dataclass(frozen=True)
class Think:
    """`(think)`: synch mode asks for this cycle's commands, ended by `(done)`."""


@dataclass(frozen=True)
class ChangePlayerType:
    """A player changed type; the type is told only for teammates."""

    unum: int
    player_type: int | None


@dataclass(frozen=True)
class Score:
    """The reply to `(score)`: time and the goals of the receiver's team and the other."""

    time: int
    own: int
    opp: int


@dataclass(frozen=True)
class TeamNames:
    """The reply to the trainer's `(team_names)`; None for a side with no team yet."""

    left: str | None
    right: str | None


@dataclass(frozen=True)
class CheckBall:
    """The reply to `(check_ball)`: `in_field`, `goal_l`, `goal_r` or `out_of_field`."""

    time: int
    status: str


@dataclass(frozen=True)
class Ok:
    """Any other `(ok COMMAND ARGS...)` such as `(ok move)` or `(ok ear on)`."""

    command: str
    args: tuple[ParamValue, ...] = ()


@dataclass(frozen=True)
class Clang:
    """`(clang (ver [NAME] MIN MAX))`: the coach-language versions a client supports."""

    name: str | None
    min_version: int
    max_version: int


@dataclass(frozen=True)
class ErrorMessage:
    """`(error ...)`, e.g. `illegal_command_form`, `no_more_team`, `unknown_command`."""

    text: str


@dataclass(frozen=True)
class WarningMessage:
    """`(warning ...)`, e.g. `message_not_null_terminated` (the command still ran)."""

    text: str


@dataclass(frozen=True)
class UnknownMessage:
    """A well-formed S-expression whose head this module does not know."""

    head: str
    text: str


Message: TypeAlias = (
    InitReply
    | CoachInit
    | Reconnect
    | ServerParam
    | PlayerParam
    | PlayerType
    | SenseBody
    | See
    | SeeGlobal
    | FullState
    | Hear
    | Think
    | ChangePlayerType
    | Score
    | TeamNames
    | CheckBall
    | Ok
    | Clang
    | ErrorMessage
    | WarningMessage
    | UnknownMessage
)

MessageT = TypeVar("MessageT")


def latest(messages: Sequence[Message], kind: type[MessageT]) -> MessageT | None:
    """The last message of type `kind` in `messages`, or None."""
    for message in reversed(messages):
        if isinstance(message, kind):
            return message
    return None
