"""Text of the commands clients send to rcssserver 19.

Each builder returns one command, e.g. `dash(80)` -> `"(dash 80)"`; several may share a
datagram (`dash(50) + done()`), which a client ends with a NUL byte (without it the server
warns `message_not_null_terminated` but still executes the command). Numbers are written
compactly and must be finite: integers as integers, floats rounded to 4 decimals with trailing
zeros dropped but one kept (`-69.8`, `0.0`, `52.0`). The server clips out-of-range powers and
angles silently, so builders only check what it would reject: names and non-finite numbers.

Players (port 6000, then the dedicated port the server replies from):
`init_player`, `reconnect`, `dash`, `turn`, `kick`, `tackle`, `catch`, `move`, `turn_neck`,
`say`, `change_view`, `pointto`, `attentionto`, `score`, `sense_body`, `bye`, `done`.
Trainer (port 6001): `init_trainer`, `start`, `change_mode`, `move_ball`, `move_player`,
`recover`, `look`, `check_ball`, `team_names`, `eye`, `ear`, `change_player_type`,
`trainer_say`, `done` (in synch mode with the eye on, also after each `see_global`).

Coordinates: a player's `move` is in its own half's frame (the server mirrors it for the right
team); the trainer's moves are global and never mirrored, angles in degrees.
"""

from __future__ import annotations

import math
import numbers
import re

from rcss_bridge.protocol.playmodes import PlayMode

PROTOCOL_VERSION = 19
DECIMALS = 4
VIEW_WIDTHS = ("narrow", "normal", "wide")
SAY_MSG_SIZE = 10  # server_param say_msg_size: longer player messages are dropped silently

_TEAM_NAME = re.compile(r"[A-Za-z0-9_+-]{1,15}")  # the server reads at most 15 characters
_SAY_TEXT = re.compile(r"[ !#-'*-~]*")  # printable ASCII without '"', '(' and ')'
_TRAINER_SAY_TEXT = re.compile(r"[!#-'*-~]+")  # sent unquoted, so no spaces either


def format_number(value: float) -> str:
    """Compact, finite text of a command argument.

    >>> format_number(80), format_number(-69.8), format_number(0.0), format_number(1 / 3)
    ('80', '-69.8', '0.0', '0.3333')
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"a command argument must be a real number, got {value!r}")
    if isinstance(value, numbers.Integral):
        return str(int(value))
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"a command argument must be finite, got {number}")
    text = f"{number:.{DECIMALS}f}".rstrip("0")
    text = text + "0" if text.endswith(".") else text
    return "0.0" if text == "-0.0" else text


def _command(name: str, *parts: str) -> str:
    return "(" + " ".join((name, *parts)) + ")"


def _numeric(name: str, *values: float) -> str:
    """A command whose arguments are all numbers."""
    return _command(name, *map(format_number, values))


def _team(name: str) -> str:
    if not isinstance(name, str) or _TEAM_NAME.fullmatch(name) is None:
        raise ValueError(f"team name {name!r} must be 1 to 15 of A-Z a-z 0-9 _ + -")
    return name


def _unum(unum: int) -> int:
    if isinstance(unum, bool) or not isinstance(unum, numbers.Integral) or not 1 <= unum <= 11:
        raise ValueError(f"uniform number must be an integer in 1..11, got {unum!r}")
    return int(unum)


# Players.


def init_player(team: str, *, version: int | None = PROTOCOL_VERSION, goalie: bool = False) -> str:
    """`(init TEAM (version 19) [(goalie)])`; version None speaks the server's default (3)."""
    parts = [f"(init {_team(team)}"]
    if version is not None:
        parts.append(f"(version {_version(version)})")
    if goalie:
        parts.append("(goalie)")
    return " ".join(parts) + ")"


def _version(version: int) -> int:
    if isinstance(version, bool) or not isinstance(version, numbers.Integral) or version < 1:
        raise ValueError(f"protocol version must be a positive integer, got {version!r}")
    return int(version)


def reconnect(team: str, unum: int) -> str:
    return _command("reconnect", _team(team), str(_unum(unum)))


def dash(power: float, direction: float | None = None) -> str:
    """`(dash POWER [DIR])`: power in [-100, 100], direction relative to the body in degrees."""
    return _numeric("dash", power) if direction is None else _numeric("dash", power, direction)


def turn(moment: float) -> str:
    """`(turn MOMENT)`: degrees in [-180, 180], reduced by the player's inertia and speed."""
    return _numeric("turn", moment)


def kick(power: float, direction: float) -> str:
    """`(kick POWER DIR)`: power in [-100, 100], direction relative to the body."""
    return _numeric("kick", power, direction)


def tackle(direction: float, *, foul: bool | None = None) -> str:
    """`(tackle DIR [on|off])`: direction relative to the body; `foul` on asks for a foul."""
    if foul is None:
        return _numeric("tackle", direction)
    return _command("tackle", format_number(direction), "on" if foul else "off")


def catch(direction: float) -> str:
    """`(catch DIR)`: goalies only, direction relative to the body."""
    return _numeric("catch", direction)


def move(x: float, y: float) -> str:
    """`(move X Y)`: teleport before kick-off or after a goal (own-half frame, see above)."""
    return _numeric("move", x, y)


def turn_neck(angle: float) -> str:
    return _numeric("turn_neck", angle)


def say(message: str, *, max_length: int = SAY_MSG_SIZE) -> str:
    """`(say "MESSAGE")`: printable ASCII without quotes or parentheses, at most `max_length`."""
    if _SAY_TEXT.fullmatch(message) is None or not 0 < len(message) <= max_length:
        raise ValueError(f"say message {message!r} must be 1..{max_length} printable characters")
    return f'(say "{message}")'


def change_view(width: str) -> str:
    """`(change_view WIDTH)`; in synch_see mode (v18+) the quality cannot be changed."""
    if width not in VIEW_WIDTHS:
        raise ValueError(f"view width must be one of {VIEW_WIDTHS}, got {width!r}")
    return _command("change_view", width)


def pointto(distance: float | None, direction: float | None = None) -> str:
    """`(pointto DIST DIR)`, or `(pointto off)` when distance is None."""
    if distance is None:
        return "(pointto off)"
    if direction is None:
        raise ValueError("pointto needs a direction with its distance")
    return _numeric("pointto", distance, direction)


def attentionto(team: str | None, unum: int | None = None) -> str:
    """`(attentionto our|opp UNUM)`, or `(attentionto off)` when team is None."""
    if team is None:
        return "(attentionto off)"
    if team not in ("our", "opp") or unum is None:
        raise ValueError("attentionto needs team 'our' or 'opp' and a uniform number")
    return _command("attentionto", team, str(_unum(unum)))


def score() -> str:
    return "(score)"


def sense_body() -> str:
    return "(sense_body)"


def bye() -> str:
    return "(bye)"


def done() -> str:
    """`(done)`: ends this cycle's commands in synch mode (players and trainer)."""
    return "(done)"


# Trainer.


def init_trainer(*, version: int = PROTOCOL_VERSION) -> str:
    return f"(init (version {_version(version)}))"


def start() -> str:
    return "(start)"


def change_mode(mode: PlayMode | str) -> str:
    """`(change_mode MODE)`; the server answers `(error illegal_mode)` for unknown names."""
    try:
        play_mode = PlayMode(mode)
    except ValueError:
        raise ValueError(f"unknown play mode {mode!r}") from None
    return _command("change_mode", play_mode.value)


def move_ball(x: float, y: float, vx: float | None = None, vy: float | None = None) -> str:
    """`(move (ball) X Y)` or, with a velocity, `(move (ball) X Y 0 VX VY)`.

    The server reads the ball like a player (X Y [DIR [VX VY]]) and ignores DIR, so the
    velocity needs the 0 in front of it.
    """
    if (vx is None) != (vy is None):
        raise ValueError("give both vx and vy, or neither")
    numbers = (x, y) if vx is None or vy is None else (x, y, 0, vx, vy)
    return _command("move", "(ball)", *map(format_number, numbers))


def move_player(
    team: str,
    unum: int,
    x: float,
    y: float,
    direction: float | None = None,
    vx: float | None = None,
    vy: float | None = None,
) -> str:
    """`(move (player TEAM UNUM) X Y [DIR [VX VY]])`, global coordinates and body direction."""
    if (vx is None) != (vy is None) or (vx is not None and direction is None):
        raise ValueError("a velocity needs both vx and vy and a direction")
    args: list[float] = [x, y]
    if direction is not None:
        args.append(direction)
    if vx is not None and vy is not None:
        args += [vx, vy]
    return _command("move", f"(player {_team(team)} {_unum(unum)})", *map(format_number, args))


def recover() -> str:
    """`(recover)`: resets every player's stamina, recovery and effort."""
    return "(recover)"


def look() -> str:
    return "(look)"


def check_ball() -> str:
    return "(check_ball)"


def team_names() -> str:
    return "(team_names)"


def eye(on: bool) -> str:
    """`(eye on)`: a `see_global` every cycle (answer each with `done` in synch mode)."""
    return "(eye on)" if on else "(eye off)"


def ear(on: bool) -> str:
    """`(ear on)`: the trainer hears the referee and the players."""
    return "(ear on)" if on else "(ear off)"


def change_player_type(team: str, unum: int, player_type: int) -> str:
    if isinstance(player_type, bool) or not isinstance(player_type, numbers.Integral):
        raise ValueError(f"player type must be an integer, got {player_type!r}")
    return _command("change_player_type", _team(team), str(_unum(unum)), str(int(player_type)))


def trainer_say(message: str) -> str:
    """`(say MESSAGE)` from the trainer: one word, heard as `(hear T referee "MESSAGE")`."""
    if _TRAINER_SAY_TEXT.fullmatch(message) is None:
        raise ValueError(f"trainer message {message!r} must be one printable word")
    return f"(say {message})"
