"""Parsers of the visual messages: a player's `see`, the trainer's `see_global` / `ok look`, and
`fullstate`. `rcss_bridge.protocol.parse.parse_message` dispatches here; the grammar (rcssserver 19,
`serializerplayerstdv13/14.cpp`, `serializercoachstdv14.cpp`, `fullstatesender.cpp`) is:

    see object      ((NAME) DIST DIR [DIST_CHG DIR_CHG])             flags (f ..), goals (g ..),
                                                                     the ball (b)
                    ((l X) DIST DIR)                                 lines
                    ((p ["TEAM" [UNUM [goalie]]]) DIST DIR [POINT]   far players
                    ((p "TEAM" UNUM [goalie]) DIST DIR DIST_CHG DIR_CHG BODY HEAD [POINT] [t|k])
                    ((F) D DIR) ((G) D DIR) ((B) D DIR) ((P) D DIR)  close, outside the view cone
    global object   ((g r) X Y)  ((b) X Y VX VY)
                    ((p "TEAM" UNUM [goalie]) X Y VX VY BODY NECK [POINT] [t|k|f] [y|r])
    fullstate item  (pmode MODE) (vmode Q W) (count ..) (arm ..) (score OWN OPP) ((b) X Y VX VY)
                    ((p SIDE UNUM [g] TYPE) X Y VX VY BODY NECK [PDIST PDIR]
                        (focus_point D DIR) (stamina S E R C) [t|k|f] [y|r])

Protocol 3-6 long names (`(flag c t)`, `(player Alpha 1)`, `(Ball)`) are read as well.
"""

from __future__ import annotations

from rcss_bridge.protocol.landmarks import LANDMARKS, LINES
from rcss_bridge.protocol.messages import (
    ArmState,
    Card,
    FullState,
    FullStatePlayer,
    GlobalBall,
    GlobalLandmark,
    GlobalPlayer,
    See,
    SeeGlobal,
    SeenBall,
    SeenLandmark,
    SeenLine,
    SeenPlayer,
    Side,
)
from rcss_bridge.protocol.playmodes import PlayMode, parse_play_mode
from rcss_bridge.protocol.sexp import (
    Atom,
    ProtocolError,
    SExpr,
    as_float,
    as_int,
    as_list,
    as_symbol,
    as_text,
    describe,
    expect_len,
    format_atom,
    named_int,
    named_items,
)

_LONG_KINDS = {
    "flag": "f",
    "goal": "g",
    "line": "l",
    "ball": "b",
    "player": "p",
    "Flag": "F",
    "Goal": "G",
    "Ball": "B",
    "Player": "P",
}
_CARDS: dict[SExpr, Card] = {"yellow": "yellow", "red": "red"}
_STATE_FLAGS = frozenset(("t", "k", "f", "y", "r"))


def _name_parts(name: str) -> tuple[Atom, ...]:
    return tuple(int(part) if part.isdigit() else part for part in name.split())


# ("f", "t", "l", 50) -> "f t l 50": the parsed name of every standard landmark and line.
_NAME_KEYS: dict[tuple[object, ...], str] = {_name_parts(n): n for n in (*LANDMARKS, *LINES)}
# the same names as text, as the server writes them ("f t l 50"; rcss_bridge.protocol.fast)
STANDARD_NAMES: frozenset[str] = frozenset(_NAME_KEYS.values())


def as_side(value: SExpr) -> Side:
    if value == "l" and type(value) is str:
        return "l"
    if value == "r" and type(value) is str:
        return "r"
    raise ProtocolError(f"expected side l or r, got {describe(value)}")


def as_card(value: SExpr) -> Card:
    card = _CARDS.get(value) if type(value) is str else None
    if card is None:
        raise ProtocolError(f"expected card yellow or red, got {describe(value)}")
    return card


def as_play_mode(value: SExpr) -> PlayMode:
    mode = parse_play_mode(as_symbol(value))
    if mode is None:
        raise ProtocolError(f"unknown play mode {describe(value)}")
    return mode


def parse_arm(args: list[SExpr]) -> ArmState:
    """The items `(movable N) (expires N) (target DIST DIR) (count N)` of an `arm`."""
    items = named_items(args, "arm")
    target = items.get("target", [0, 0])
    expect_len(target, 2, "(target DIST DIR)")
    return ArmState(
        movable=named_int(items, "movable"),
        expires=named_int(items, "expires"),
        target_dist=as_float(target[0]),
        target_dir=as_float(target[1]),
        count=named_int(items, "count"),
    )


def _object_kind(obj: SExpr) -> tuple[str, list[SExpr], list[SExpr]]:
    """Split `((KIND PART...) VALUE...)` into the short kind, the name list and the object."""
    if not isinstance(obj, list) or len(obj) < 3:
        raise ProtocolError(f"expected ((NAME) VALUES...), got {describe(obj)}")
    name = obj[0]
    kind = name[0] if isinstance(name, list) and name else None
    if not isinstance(name, list) or type(kind) is not str:
        raise ProtocolError(f"expected an object name, got {describe(obj)}")
    return _LONG_KINDS.get(kind, kind), name, obj


def _landmark_name(kind: str, name: list[SExpr]) -> str:
    """The table name of a landmark or line (`["f", "t", "l", 50]` -> "f t l 50")."""
    parts = name[1:]
    try:  # a short name is its own key; a long one ("flag") gets the short kind first
        known = _NAME_KEYS.get(tuple(name) if kind is name[0] else (kind, *parts))
    except TypeError:  # a list inside the name is unhashable
        raise ProtocolError(f"bad landmark name {describe(name)}") from None
    if known is not None:
        return known
    words = [kind]
    for part in parts:
        if isinstance(part, list):
            raise ProtocolError(f"bad landmark name {describe(name)}")
        words.append(format_atom(part))
    return " ".join(words)


def _numbers(values: list[SExpr]) -> tuple[list[float], list[SExpr]]:
    """The leading numbers of `values` (as floats) and what follows them."""
    numbers: list[float] = []
    for value in values:
        if not isinstance(value, int | float):
            break
        numbers.append(float(value))
    return numbers, values[len(numbers) :]


def _state_flags(flags: list[SExpr]) -> tuple[bool, bool, bool, Card | None]:
    """Tackling, kicking, foul-charged and card from the trailing `t k f y r` symbols."""
    if not flags:
        return False, False, False, None
    for flag in flags:
        if type(flag) is not str or flag not in _STATE_FLAGS:
            raise ProtocolError(f"unknown player flag {describe(flag)}")
    card: Card | None = "yellow" if "y" in flags else "red" if "r" in flags else None
    return "t" in flags, "k" in flags, "f" in flags, card


def parse_see(time_value: SExpr, objects: list[SExpr]) -> See:
    """`(see TIME OBJECT...)` of a player."""
    landmarks: list[SeenLandmark] = []
    lines: list[SeenLine] = []
    players: list[SeenPlayer] = []
    ball: SeenBall | None = None
    for obj in objects:
        kind, name, obj = _object_kind(obj)
        if kind == "f" or kind == "g":  # most objects: keep this path short
            label = _landmark_name(kind, name)
            landmarks.append(SeenLandmark(label, kind == "g", *_polar(obj)))
        elif kind == "p" or kind == "P":
            players.append(seen_player(kind == "p", name, obj[1:]))
        elif kind == "F" or kind == "G":
            expect_len(name, 1, "(F) or (G)")
            landmarks.append(SeenLandmark(None, kind == "G", *_polar(obj)))
        elif kind == "l":
            expect_len(obj, 3, "((l X) DIST DIR)")
            lines.append(SeenLine(_landmark_name(kind, name), as_float(obj[1]), as_float(obj[2])))
        elif kind == "b" or kind == "B":
            expect_len(name, 1, "(b) or (B)")
            if ball is not None:
                raise ProtocolError("two balls in one see")
            ball = SeenBall(*_polar(obj), in_view=kind == "b")
        else:
            raise ProtocolError(f"unknown see object {describe(name)}")
    return See(as_int(time_value), tuple(landmarks), tuple(lines), ball, tuple(players))


def _polar(obj: list[SExpr]) -> tuple[float, float, float | None, float | None]:
    """`(NAME DIST DIR [DIST_CHG DIR_CHG])` of a landmark or ball."""
    size = len(obj)
    distance, direction = obj[1], obj[2]
    if size == 3 and isinstance(distance, int | float) and isinstance(direction, int | float):
        return float(distance), float(direction), None, None  # the common case, inlined
    if size == 3:
        return as_float(distance), as_float(direction), None, None
    if size == 5:
        return as_float(distance), as_float(direction), as_float(obj[3]), as_float(obj[4])
    raise ProtocolError(f"expected (NAME DIST DIR [DIST_CHG DIR_CHG]), got {describe(obj)}")


def _player_name(name: list[SExpr]) -> tuple[str | None, int | None, bool]:
    """Team, unum and goalie flag of `(p ["TEAM" [UNUM [goalie]]])`."""
    team = as_text(name[1]) if len(name) > 1 else None
    unum = as_int(name[2]) if len(name) > 2 else None
    if len(name) > 3 and (len(name) > 4 or name[3] != "goalie" or type(name[3]) is not str):
        raise ProtocolError(f"bad player name {describe(name)}")
    return team, unum, len(name) == 4


def seen_player(in_view: bool, name: list[SExpr], values: list[SExpr]) -> SeenPlayer:
    if not in_view and len(name) > 1:
        raise ProtocolError("(P) carries no name")
    team, unum, goalie = _player_name(name)
    numbers, flags = _numbers(values)
    tackling, kicking, fouled, card = _state_flags(flags)
    count = len(numbers)
    dist_change = dir_change = body = head = point = None
    if count == 3:
        point = numbers[2]
    elif count in (4, 6, 7):
        dist_change, dir_change = numbers[2], numbers[3]
        if count >= 6:
            body, head = numbers[4], numbers[5]
        if count == 7:
            point = numbers[6]
    elif count != 2:
        raise ProtocolError(f"a seen player has 2, 3, 4, 6 or 7 numbers, got {count}")
    return SeenPlayer(
        team, unum, goalie, numbers[0], numbers[1], dist_change, dir_change, body, head, point,
        tackling, kicking, fouled, card, in_view,
    )  # fmt: skip


def parse_global_view(time_value: SExpr, objects: list[SExpr], *, is_look: bool) -> SeeGlobal:
    """`(see_global TIME OBJECT...)` or `(ok look TIME OBJECT...)` of the trainer."""
    landmarks: list[GlobalLandmark] = []
    players: list[GlobalPlayer] = []
    ball: GlobalBall | None = None
    for obj in objects:
        kind, name, obj = _object_kind(obj)
        if kind == "g" or kind == "f":
            expect_len(obj, 3, "((g X) X Y)")
            label = _landmark_name(kind, name)
            landmarks.append(GlobalLandmark(label, as_float(obj[1]), as_float(obj[2])))
        elif kind == "b":
            expect_len(name, 1, "(b)")
            expect_len(obj, 5, "((b) X Y VX VY)")
            if ball is not None:
                raise ProtocolError("two balls in one view")
            ball = GlobalBall(*(as_float(v) for v in obj[1:]))
        elif kind == "p":
            players.append(global_player(name, obj[1:]))
        else:
            raise ProtocolError(f"unknown global object {describe(name)}")
    return SeeGlobal(as_int(time_value), tuple(landmarks), ball, tuple(players), is_look=is_look)


def global_player(name: list[SExpr], values: list[SExpr]) -> GlobalPlayer:
    team, unum, goalie = _player_name(name)
    if team is None or unum is None:
        raise ProtocolError(f"a global player needs team and unum, got {describe(name)}")
    numbers, flags = _numbers(values)
    if len(numbers) not in (6, 7):
        raise ProtocolError(f"a global player has 6 or 7 numbers, got {len(numbers)}")
    tackling, kicking, fouled, card = _state_flags(flags)
    x, y, vx, vy, body, neck = numbers[:6]
    point = numbers[6] if len(numbers) == 7 else None
    return GlobalPlayer(
        team, unum, goalie, x, y, vx, vy, body, neck, point, tackling, kicking, fouled, card
    )


def parse_fullstate(time_value: SExpr, items: list[SExpr]) -> FullState:
    """`(fullstate TIME ITEM...)` sent with `server::fullstate_l/r`."""
    sections: dict[str, list[SExpr]] = {}
    ball: GlobalBall | None = None
    players: list[FullStatePlayer] = []
    for item in items:
        item = as_list(item)
        if not item:
            raise ProtocolError("empty fullstate item")
        head = item[0]
        if isinstance(head, list):
            kind = head[0] if head else None
            if kind == "b" and len(head) == 1:
                expect_len(item, 5, "((b) X Y VX VY)")
                ball = GlobalBall(*(as_float(v) for v in item[1:]))
            elif kind == "p":
                players.append(_fullstate_player(head, item[1:]))
            else:
                raise ProtocolError(f"unknown fullstate object {describe(head)}")
        else:
            sections[as_symbol(head)] = item[1:]
    for required in ("pmode", "vmode", "score"):
        if required not in sections:
            raise ProtocolError(f"fullstate without ({required} ...)")
    if ball is None:
        raise ProtocolError("fullstate without the ball")
    pmode, vmode, score = sections["pmode"], sections["vmode"], sections["score"]
    expect_len(pmode, 1, "(pmode MODE)")
    expect_len(vmode, 2, "(vmode QUALITY WIDTH)")
    expect_len(score, 2, "(score OWN OPP)")
    return FullState(
        time=as_int(time_value),
        play_mode=as_play_mode(pmode[0]),
        view_quality=as_symbol(vmode[0]),
        view_width=as_symbol(vmode[1]),
        counts=tuple(as_int(count) for count in sections.get("count", [])),
        arm=parse_arm(sections["arm"]) if "arm" in sections else None,
        score_own=as_int(score[0]),
        score_opp=as_int(score[1]),
        ball=ball,
        players=tuple(players),
    )


def _fullstate_player(name: list[SExpr], values: list[SExpr]) -> FullStatePlayer:
    if len(name) == 5 and name[3] == "g" and type(name[3]) is str:
        goalie = True
    elif len(name) == 4:
        goalie = False
    else:
        raise ProtocolError(f"expected (p SIDE UNUM [g] TYPE), got {describe(name)}")
    numbers, rest = _numbers(values)
    if len(numbers) not in (6, 8):
        raise ProtocolError(f"a fullstate player has 6 or 8 numbers, got {len(numbers)}")
    point_dist, point_dir = (numbers[6], numbers[7]) if len(numbers) == 8 else (None, None)
    focus: list[SExpr] = []
    stamina: list[SExpr] = []
    flags: list[SExpr] = []
    for item in rest:
        if isinstance(item, list) and item and item[0] == "focus_point":
            focus = item[1:]
            expect_len(focus, 2, "(focus_point DIST DIR)")
        elif isinstance(item, list) and item and item[0] == "stamina":
            stamina = item[1:]
        else:
            flags.append(item)
    if len(stamina) not in (3, 4):
        raise ProtocolError("expected (stamina STAMINA EFFORT RECOVERY [CAPACITY])")
    tackling, kicking, fouled, card = _state_flags(flags)
    focus_dist = as_float(focus[0]) if focus else None
    focus_dir = as_float(focus[1]) if focus else None
    return FullStatePlayer(
        side=as_side(name[1]),
        unum=as_int(name[2]),
        goalie=goalie,
        player_type=as_int(name[-1]),
        x=numbers[0], y=numbers[1], vx=numbers[2], vy=numbers[3], body=numbers[4], neck=numbers[5],
        stamina=as_float(stamina[0]),
        effort=as_float(stamina[1]),
        recovery=as_float(stamina[2]),
        stamina_capacity=as_float(stamina[3]) if len(stamina) == 4 else None,
        point_dist=point_dist,
        point_dir=point_dir,
        focus_dist=focus_dist,
        focus_dir=focus_dir,
        tackling=tackling,
        kicking=kicking,
        fouled=fouled,
        card=card,
    )  # fmt: skip
