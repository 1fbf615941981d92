"""Fast readers of the messages every cycle brings: `sense_body`, `see` and `see_global`.

    message = read_fast(text)   # the message, or None: parse_message's general path reads it

Each reader takes the text only when it is in the server's own layout (rcssserver 19: its
items in its order, one space apart, numbers in plain decimal notation, team names quoted);
one regular expression checks the whole text, and the values are read from it directly,
without the S-expression tree. Any other text returns None, and `parse_message` reads it
with the general parser, which gives the same message where both apply
(`tests/rcss_bridge/test_fast_parse.py` compares them on recorded and generated messages).
A collection step reads one `sense_body` per player a cycle, a `see` every few cycles and the
coach's `see_global`: 92 % of a 2v2 game's datagrams. `benchmarks/rcss_parse.py` times both
paths on what real games send.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Final

from rcss_bridge.protocol.messages import (
    ArmState,
    BodyCounts,
    GlobalBall,
    GlobalLandmark,
    Message,
    See,
    SeeGlobal,
    SeenBall,
    SeenLandmark,
    SeenLine,
    SenseBody,
)
from rcss_bridge.protocol.sexp import ProtocolError, Quoted, SExpr
from rcss_bridge.protocol.visual import (
    STANDARD_NAMES,
    as_card,
    as_side,
    global_player,
    seen_player,
)

# A number as the server writes it: its int() / float() reading is the general grammar's.
# (No leading zeros: float("-00") is -0.0 where the grammar reads the int 0; "-0" is the one
# int whose float() differs from float(int()), see `_float`.)
_INT = r"-?[0-9]{1,9}"
_NUM = r"-?(?:0|[1-9][0-9]{0,14})(?:\.[0-9]{1,15})?(?:[eE][-+]?[0-9]{1,2})?"


def _float(text: str) -> float:
    """A number's value as the general parser gives it (the int -0 is 0.0, not -0.0)."""
    return 0.0 if text == "-0" else float(text)


def _group(name: str, pattern: str) -> str:
    return f"(?P<{name}>{pattern})"


_COUNT_NAMES: Final = tuple(BodyCounts.__dataclass_fields__)  # the server's order
_HIT = r"\((?:ball|player|post)\)"
_SENSE_BODY_ITEMS = (
    f"view_mode {_group('quality', '[a-z_]+')} {_group('width', '[a-z_]+')}",
    f"stamina {_group('stamina', _NUM)} {_group('effort', _NUM)}(?: {_group('capacity', _NUM)})?",
    f"speed {_group('speed', _NUM)}(?: {_group('speed_dir', _NUM)})?",
    f"head_angle {_group('head_angle', _NUM)}",
    *(f"{name} {_group(name, _INT)}" for name in _COUNT_NAMES),
    rf"arm \(movable {_group('movable', _INT)}\) \(expires {_group('expires', _INT)}\)"
    rf" \(target {_group('arm_dist', _NUM)} {_group('arm_dir', _NUM)}\)"
    rf" \(count {_group('arm_count', _INT)}\)",
    rf"focus \(target (?:none|{_group('focus_side', '[lr]')} {_group('focus_unum', _INT)})\)"
    rf" \(count {_group('focus_count', _INT)}\)",
    rf"tackle \(expires {_group('tackle_expires', _INT)}\)"
    rf" \(count {_group('tackle_count', _INT)}\)",
    f"collision (?:none|{_group('collisions', f'{_HIT}(?: {_HIT})*')})",
    rf"foul \(charged {_group('charged', _INT)}\) \(card {_group('card', 'none|yellow|red')}\)",
)
_SENSE_BODY_RE = re.compile(
    f"\\(sense_body {_group('time', _INT)}"
    + "".join(f" \\({item}\\)" for item in _SENSE_BODY_ITEMS)
    + rf"(?: \(focus_point {_group('point_dist', _NUM)} {_group('point_dir', _NUM)}\))?\)"
)


def _optional_float(text: str | None) -> float | None:
    return None if text is None else _float(text)


def read_sense_body(text: str) -> SenseBody | None:
    match = _SENSE_BODY_RE.fullmatch(text)
    if match is None:
        return None
    get = match.group
    side, collisions, card, point_dist = (
        get("focus_side"),
        get("collisions"),
        get("card"),
        get("point_dist"),
    )
    return SenseBody(
        time=int(get("time")),
        view_quality=get("quality"),
        view_width=get("width"),
        stamina=_float(get("stamina")),
        effort=_float(get("effort")),
        stamina_capacity=_optional_float(get("capacity")),
        speed=_float(get("speed")),
        speed_dir=_optional_float(get("speed_dir")),
        head_angle=_float(get("head_angle")),
        counts=BodyCounts(*(int(get(name)) for name in _COUNT_NAMES)),
        arm=ArmState(
            movable=int(get("movable")),
            expires=int(get("expires")),
            target_dist=_float(get("arm_dist")),
            target_dir=_float(get("arm_dir")),
            count=int(get("arm_count")),
        ),
        focus_target=None if side is None else (as_side(side), int(get("focus_unum"))),
        focus_count=int(get("focus_count")),
        tackle_expires=int(get("tackle_expires")),
        tackle_count=int(get("tackle_count")),
        collisions=() if collisions is None else tuple(collisions[1:-1].split(") (")),
        foul_charged=int(get("charged")),
        card=None if card == "none" else as_card(card),
        focus_point=None if point_dist is None else (_float(point_dist), _float(get("point_dir"))),
    )


# A seen or global object: `((NAME) VALUE...)`, its name a landmark's or line's short name,
# the ball, or a player (`p`, a quoted team name, a shirt number, `goalie`); its values
# numbers, then a player's state flags.
_NAME = r'(?:[fgl](?: [a-z0-9]+)*|[bBFGP]|p(?: "[^ ()"\\]*"(?: [0-9]{1,2}(?: goalie)?)?)?)'
_OBJECT = rf"\(\({_NAME}\)(?: {_NUM})+(?: [tkfyr])*\)"
_SEE_RE = re.compile(rf"\(see ({_INT})((?: {_OBJECT})*)\)")
_SEE_GLOBAL_RE = re.compile(rf"\(see_global ({_INT})((?: {_OBJECT})*)\)")
_OBJECTS_RE = re.compile(r"\(\(([^()]*)\) ([^()]*)\)")
_FLAGS: Final = frozenset("tkfyr")


def _values(text: str) -> list[SExpr]:
    """A player's values as the general parser gives them to `seen_player`: numbers, then
    flags."""
    return [value if value in _FLAGS else _float(value) for value in text.split(" ")]


def _player_name(text: str) -> list[SExpr]:
    """`p "Beta" 1 goalie` -> the general parser's `["p", Quoted("Beta"), 1, "goalie"]`."""
    parts = text.split(" ")
    name: list[SExpr] = [parts[0]]
    if len(parts) > 1:
        name.append(Quoted(parts[1][1:-1]))
    if len(parts) > 2:
        name.append(int(parts[2]))
    name.extend(parts[3:])
    return name


def _polar(numbers: list[str]) -> tuple[float, float, float | None, float | None] | None:
    """`DIST DIR [DIST_CHG DIR_CHG]` of a seen landmark or ball; None for other counts."""
    if len(numbers) == 2:
        return _float(numbers[0]), _float(numbers[1]), None, None
    if len(numbers) == 4:
        return tuple(_float(number) for number in numbers)  # type: ignore[return-value]
    return None


def read_see(text: str) -> See | None:
    match = _SEE_RE.fullmatch(text)
    if match is None:
        return None
    landmarks: list[SeenLandmark] = []
    lines: list[SeenLine] = []
    players = []
    ball: SeenBall | None = None
    for name, values in _OBJECTS_RE.findall(match.group(2)):
        kind = name[0]
        if kind == "p" or kind == "P":
            players.append(seen_player(kind == "p", _player_name(name), _values(values)))
            continue
        polar = _polar(values.split(" "))
        if polar is None:
            return None  # the general path says what is wrong
        if kind == "f" or kind == "g" or kind == "l":
            if name not in STANDARD_NAMES:
                return None
            if kind != "l":
                landmarks.append(SeenLandmark(name, kind == "g", *polar))
            elif polar[2] is None:
                lines.append(SeenLine(name, polar[0], polar[1]))
            else:
                return None
        elif kind == "F" or kind == "G":
            landmarks.append(SeenLandmark(None, kind == "G", *polar))
        elif ball is None:  # b or B
            ball = SeenBall(*polar, in_view=kind == "b")
        else:
            return None
    return See(int(match.group(1)), tuple(landmarks), tuple(lines), ball, tuple(players))


def read_see_global(text: str) -> SeeGlobal | None:
    match = _SEE_GLOBAL_RE.fullmatch(text)
    if match is None:
        return None
    landmarks: list[GlobalLandmark] = []
    players = []
    ball: GlobalBall | None = None
    for name, values in _OBJECTS_RE.findall(match.group(2)):
        kind = name[0]
        if kind == "p":
            players.append(global_player(_player_name(name), _values(values)))
            continue
        numbers = [_float(number) for number in values.split(" ")]
        if (kind == "g" or kind == "f") and len(numbers) == 2:
            if name not in STANDARD_NAMES:
                return None
            landmarks.append(GlobalLandmark(name, *numbers))
        elif name == "b" and len(numbers) == 4 and ball is None:
            ball = GlobalBall(*numbers)
        else:
            return None
    return SeeGlobal(int(match.group(1)), tuple(landmarks), ball, tuple(players), is_look=False)


_READERS: Final[dict[str, Callable[[str], Message | None]]] = {
    "(sense_body ": read_sense_body,
    "(see ": read_see,
    "(see_global ": read_see_global,
}


def read_fast(text: str) -> Message | None:
    """The message in `text` if it is one of the three in the server's layout, else None."""
    reader = _READERS.get(text[: text.find(" ") + 1])
    if reader is None:
        return None
    try:
        return reader(text)
    except (ProtocolError, ValueError):  # a seen player with 5 numbers, a landmark with a
        return None  # player's flag (float("t")): the general path says what is wrong
