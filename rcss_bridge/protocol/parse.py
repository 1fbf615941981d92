"""Parse one rcssserver datagram into a typed message.

    try:
        message = parse_message(datagram)
    except ProtocolError as error:
        logger.warning("skipping a malformed message: %s", error)
    else:
        if isinstance(message, See): ...

`parse_message` accepts the text (or bytes) of one datagram, with or without the server's
trailing NUL, and returns a frozen dataclass of `rcss_bridge.protocol.messages`:

| server text                                          | message                              |
|------------------------------------------------------|--------------------------------------|
| `(init l 2 before_kick_off)`                         | `InitReply(side, unum, play_mode)`   |
| `(init ok)` (trainer), `(init l ok)` (online coach)  | `CoachInit(side)`                    |
| `(reconnect r before_kick_off)`                      | `Reconnect(side, play_mode)`         |
| `(server_param (NAME VALUE)...)`, `(player_param ..)` | `ServerParam`, `PlayerParam`        |
| `(player_type (id N) (NAME VALUE)...)`               | `PlayerType(id, params)`             |
| `(sense_body T (view_mode ..) (stamina ..) ...)`     | `SenseBody`                          |
| `(see T ((f c) 42.5 -11) ((b) ..) ((p ..) ..))`      | `See` (landmarks, lines, ball, players) |
| `(see_global T ...)`, `(ok look T ...)`              | `SeeGlobal` (true positions, velocities) |
| `(fullstate T (pmode ..) ... ((p l 2 1) ..))`        | `FullState`                          |
| `(hear T referee play_on)`, `(hear referee T ..)`    | `Hear`                               |
| `(think)`, `(change_player_type 2 1)`, `(score T 0 1)` | `Think`, `ChangePlayerType`, `Score` |
| `(ok team_names ..)`, `(ok check_ball T in_field)`   | `TeamNames`, `CheckBall`             |
| `(ok COMMAND ARGS...)`, `(clang (ver 7 8))`          | `Ok(command, args)`, `Clang`         |
| `(error TEXT...)`, `(warning TEXT...)`               | `ErrorMessage`, `WarningMessage`     |
| any other well-formed message                        | `UnknownMessage(head, text)`         |

Unknown message types are logged at debug level. Anything malformed raises `ProtocolError` (a
`ValueError`, with the offending text clipped) and no other exception escapes. Visual messages
(`see`, `see_global`, `ok look`, `fullstate`) are parsed in `rcss_bridge.protocol.visual`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from rcss_bridge.protocol import visual
from rcss_bridge.protocol.fast import read_fast
from rcss_bridge.protocol.messages import (
    BodyCounts,
    ChangePlayerType,
    CheckBall,
    Clang,
    CoachInit,
    ErrorMessage,
    Hear,
    InitReply,
    Message,
    Ok,
    ParamValue,
    PlayerParam,
    PlayerType,
    Reconnect,
    Score,
    SenseBody,
    ServerParam,
    Side,
    TeamNames,
    Think,
    UnknownMessage,
    WarningMessage,
)
from rcss_bridge.protocol.sexp import (
    ProtocolError,
    Quoted,
    SExpr,
    as_float,
    as_int,
    as_list,
    as_symbol,
    as_text,
    clip,
    expect_len,
    named_int,
    named_items,
    parse_sexp,
    to_text,
)
from rcss_bridge.protocol.visual import as_card, as_play_mode, as_side, parse_arm

logger = logging.getLogger(__name__)

# Exceptions a parser bug could raise; parse_message turns them into ProtocolError as well.
_UNEXPECTED = (LookupError, TypeError, ValueError, AttributeError, ArithmeticError)


def parse_message(text: str | bytes, *, fast: bool = True) -> Message:
    """The typed message in one server datagram; `ProtocolError` if it is malformed.

    `fast`: read the per-cycle messages in the server's layout with `protocol.fast` (the same
    message, sooner); False parses every text with the general S-expression parser.
    """
    if not isinstance(text, str):
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as error:
            raise ProtocolError("datagram is not UTF-8", repr(text)) from error
    text = text.rstrip("\x00")
    message = read_fast(text) if fast else None
    if message is not None:
        return message
    expr = parse_sexp(text)
    head = expr[0] if expr else None
    if type(head) is not str:
        raise ProtocolError("a message starts with a symbol", text)
    parser = _PARSERS.get(head)
    if parser is None:
        logger.debug("unknown message type %r: %s", head, clip(text))
        return UnknownMessage(head=head, text=text)
    try:
        return parser(expr)
    except ProtocolError as error:
        raise ProtocolError(f"{head}: {error.reason}", text) from None
    except _UNEXPECTED as error:  # a parser bug; keep the promise of one exception type
        raise ProtocolError(f"{head}: {type(error).__name__}: {error}", text) from error


def _init(expr: list[SExpr]) -> InitReply | CoachInit:
    args = expr[1:]
    if args == ["ok"]:
        return CoachInit(side=None)
    if len(args) == 2 and args[1] == "ok":
        return CoachInit(side=as_side(args[0]))
    expect_len(args, 3, "(init SIDE UNUM PLAYMODE)")
    return InitReply(side=as_side(args[0]), unum=as_int(args[1]), play_mode=as_play_mode(args[2]))


def _reconnect(expr: list[SExpr]) -> Reconnect:
    args = expr[1:]
    expect_len(args, 2, "(reconnect SIDE PLAYMODE)")
    return Reconnect(side=as_side(args[0]), play_mode=as_play_mode(args[1]))


def _params(expr: list[SExpr]) -> dict[str, ParamValue]:
    """`(NAME VALUE)` pairs; positional values (protocol < 8) are not supported."""
    params: dict[str, ParamValue] = {}
    for item in expr[1:]:
        if type(item) is not list:
            raise ProtocolError("positional parameters (protocol < 8) are not supported")
        expect_len(item, 2, "(NAME VALUE)")
        name, value = as_symbol(item[0]), item[1]
        if isinstance(value, list):
            raise ProtocolError(f"parameter {name} has a list value")
        params[name] = str(value) if isinstance(value, Quoted) else value
    return params


def _server_param(expr: list[SExpr]) -> ServerParam:
    return ServerParam(params=_params(expr))


def _player_param(expr: list[SExpr]) -> PlayerParam:
    return PlayerParam(params=_params(expr))


def _player_type(expr: list[SExpr]) -> PlayerType:
    params = _params(expr)
    type_id = params.pop("id", None)
    if type(type_id) is not int:
        raise ProtocolError("player_type needs an integer (id N)")
    return PlayerType(id=type_id, params=params)


_COUNT_NAMES = frozenset(BodyCounts.__dataclass_fields__)


def _sense_body(expr: list[SExpr]) -> SenseBody:
    if len(expr) < 2:
        raise ProtocolError("missing time")
    items = named_items(expr[2:], "sense_body")
    for required in ("view_mode", "stamina", "speed"):
        if required not in items:
            raise ProtocolError(f"sense_body without ({required} ...)")
    view, stamina, speed = items["view_mode"], items["stamina"], items["speed"]
    expect_len(view, 2, "(view_mode QUALITY WIDTH)")
    if len(stamina) not in (2, 3) or len(speed) not in (1, 2):
        raise ProtocolError("expected (stamina STAMINA EFFORT [CAPACITY]) (speed AMOUNT [DIR])")
    counts = BodyCounts(**{name: named_int(items, name) for name in _COUNT_NAMES & items.keys()})
    head_angle = items.get("head_angle", [0])
    expect_len(head_angle, 1, "(head_angle ANGLE)")
    focus = named_items(items.get("focus", []), "focus")
    tackle = named_items(items.get("tackle", []), "tackle")
    foul = named_items(items.get("foul", []), "foul")
    card = foul.get("card", ["none"])
    expect_len(card, 1, "(card none|yellow|red)")
    focus_point = items.get("focus_point")
    if focus_point is not None:
        expect_len(focus_point, 2, "(focus_point DIST DIR)")
    return SenseBody(
        time=as_int(expr[1]),
        view_quality=as_symbol(view[0]),
        view_width=as_symbol(view[1]),
        stamina=as_float(stamina[0]),
        effort=as_float(stamina[1]),
        stamina_capacity=as_float(stamina[2]) if len(stamina) == 3 else None,
        speed=as_float(speed[0]),
        speed_dir=as_float(speed[1]) if len(speed) == 2 else None,
        head_angle=as_float(head_angle[0]),
        counts=counts,
        arm=parse_arm(items["arm"]) if "arm" in items else None,
        focus_target=_focus_target(focus.get("target", ["none"])),
        focus_count=named_int(focus, "count"),
        tackle_expires=named_int(tackle, "expires"),
        tackle_count=named_int(tackle, "count"),
        collisions=_collisions(items.get("collision", ["none"])),
        foul_charged=named_int(foul, "charged"),
        card=None if card == ["none"] else as_card(card[0]),
        focus_point=None
        if focus_point is None
        else (as_float(focus_point[0]), as_float(focus_point[1])),
    )


def _focus_target(target: list[SExpr]) -> tuple[Side, int] | None:
    if target == ["none"]:
        return None
    expect_len(target, 2, "(target SIDE UNUM)")
    return as_side(target[0]), as_int(target[1])


def _collisions(args: list[SExpr]) -> tuple[str, ...]:
    """`none`, or what was hit: `(ball)`, `(player)`, `(post)`."""
    if args == ["none"]:
        return ()
    names = []
    for item in args:
        item = as_list(item)
        expect_len(item, 1, "(ball), (player) or (post)")
        names.append(as_symbol(item[0]))
    return tuple(names)


def _hear(expr: list[SExpr]) -> Hear:
    args = expr[1:]
    if len(args) < 2:
        raise ProtocolError("(hear TIME SENDER ...)")
    first, second = args[0], args[1]
    if type(first) is str and first == "referee" and type(second) is int:
        message, quoted = _said(args[2:])  # the trainer's (hear referee T MODE)
        return Hear(time=second, sender="referee", message=message, quoted=quoted)
    time, rest = as_int(first), args[2:]
    if isinstance(second, list):  # the trainer hears a player: (hear T (p "Alpha" 2) "msg")
        goalie = len(second) == 4 and type(second[3]) is str and second[3] == "goalie"
        if not goalie:  # a goalie is (p "Alpha" 1 goalie)
            expect_len(second, 3, '(p "TEAM" UNUM [goalie])')
        message, quoted = _said(rest)
        team, unum = as_text(second[1]), as_int(second[2])
        return Hear(time, "player", message, quoted, team=team, unum=unum)
    if isinstance(second, int | float):  # by direction: (hear T DIR [our UNUM | opp] "msg")
        return _hear_player(time, float(second), rest)
    sender = as_symbol(second)
    if sender == "our":  # a teammate too far away to be understood: (hear T our 3)
        expect_len(rest, 1, "(hear T our UNUM)")
        return Hear(time, sender, None, unum=as_int(rest[0]))
    if sender == "opp":
        expect_len(rest, 0, "(hear T opp)")
        return Hear(time, sender, None)
    message, quoted = _said(rest)
    return Hear(time, sender, message, quoted)


def _hear_player(time: int, direction: float, rest: list[SExpr]) -> Hear:
    sender, unum = "player", None
    if rest and type(rest[0]) is str and rest[0] in ("our", "opp"):
        sender, rest = str(rest[0]), rest[1:]
        if sender == "our":
            if not rest:
                raise ProtocolError("(hear T DIR our UNUM MSG)")
            unum, rest = as_int(rest[0]), rest[1:]
    message, quoted = _said(rest)
    return Hear(time, sender, message, quoted, direction=direction, unum=unum)


def _said(rest: list[SExpr]) -> tuple[str, bool]:
    """The text of what was said and whether it was a quoted string."""
    if not rest:
        raise ProtocolError("hear without a message")
    if len(rest) == 1 and isinstance(rest[0], Quoted):
        return str(rest[0]), True
    return " ".join(to_text(part) for part in rest), False


def _think(expr: list[SExpr]) -> Think:
    expect_len(expr, 1, "(think)")
    return Think()


def _change_player_type(expr: list[SExpr]) -> ChangePlayerType:
    args = expr[1:]
    if len(args) not in (1, 2):
        raise ProtocolError("(change_player_type UNUM [TYPE])")
    player_type = as_int(args[1]) if len(args) == 2 else None
    return ChangePlayerType(unum=as_int(args[0]), player_type=player_type)


def _score(expr: list[SExpr]) -> Score:
    args = expr[1:]
    expect_len(args, 3, "(score TIME OWN OPP)")
    return Score(time=as_int(args[0]), own=as_int(args[1]), opp=as_int(args[2]))


def _ok(expr: list[SExpr]) -> Message:
    if len(expr) < 2:
        raise ProtocolError("(ok COMMAND ...)")
    command, args = as_symbol(expr[1]), expr[2:]
    if command == "look":
        if not args:
            raise ProtocolError("(ok look TIME ...)")
        return visual.parse_global_view(args[0], args[1:], is_look=True)
    if command == "check_ball":
        expect_len(args, 2, "(ok check_ball TIME STATUS)")
        return CheckBall(time=as_int(args[0]), status=as_symbol(args[1]))
    if command == "team_names":
        teams: dict[str, str] = {}
        for item in args:
            item = as_list(item)
            expect_len(item, 3, "(team SIDE NAME)")
            if item[0] != "team":
                raise ProtocolError("(team SIDE NAME)")
            teams[as_side(item[1])] = as_text(item[2])
        return TeamNames(left=teams.get("l"), right=teams.get("r"))
    values = tuple(
        to_text(arg) if isinstance(arg, list) else str(arg) if isinstance(arg, str) else arg
        for arg in args
    )
    return Ok(command=command, args=values)


def _text_of(expr: list[SExpr]) -> str:
    return " ".join(to_text(part) for part in expr[1:])


def _error(expr: list[SExpr]) -> ErrorMessage:
    return ErrorMessage(text=_text_of(expr))


def _warning(expr: list[SExpr]) -> WarningMessage:
    return WarningMessage(text=_text_of(expr))


def _clang(expr: list[SExpr]) -> Clang:
    expect_len(expr, 2, "(clang (ver ...))")
    ver = as_list(expr[1])
    if not ver or ver[0] != "ver" or len(ver) not in (3, 4):
        raise ProtocolError("(clang (ver [NAME] MIN MAX))")
    name = as_text(ver[1]) if len(ver) == 4 else None
    return Clang(name=name, min_version=as_int(ver[-2]), max_version=as_int(ver[-1]))


def _see(expr: list[SExpr]) -> Message:
    if len(expr) < 2:
        raise ProtocolError("(see TIME ...)")
    return visual.parse_see(expr[1], expr[2:])


def _see_global(expr: list[SExpr]) -> Message:
    if len(expr) < 2:
        raise ProtocolError("(see_global TIME ...)")
    return visual.parse_global_view(expr[1], expr[2:], is_look=False)


def _fullstate(expr: list[SExpr]) -> Message:
    if len(expr) < 2:
        raise ProtocolError("(fullstate TIME ...)")
    return visual.parse_fullstate(expr[1], expr[2:])


_PARSERS: dict[str, Callable[[list[SExpr]], Message]] = {
    "init": _init,
    "reconnect": _reconnect,
    "server_param": _server_param,
    "player_param": _player_param,
    "player_type": _player_type,
    "sense_body": _sense_body,
    "see": _see,
    "see_global": _see_global,
    "fullstate": _fullstate,
    "hear": _hear,
    "think": _think,
    "change_player_type": _change_player_type,
    "score": _score,
    "ok": _ok,
    "error": _error,
    "warning": _warning,
    "clang": _clang,
}
