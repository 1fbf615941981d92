"""The fast readers of `sense_body`, `see` and `see_global` (rcss_bridge.protocol.fast) give
the general parser's message, or its error, for every text: recorded lines, messages built in
the server's layout from random values, and those messages mutated."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rcss_bridge.fuzzing import ODD_TOKENS
from rcss_bridge.protocol.fast import read_fast
from rcss_bridge.protocol.landmarks import LANDMARKS, LINES
from rcss_bridge.protocol.messages import BodyCounts, Message
from rcss_bridge.protocol.parse import parse_message
from rcss_bridge.protocol.sexp import ProtocolError

CASES = settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
FAST_HEADS = ("(sense_body ", "(see ", "(see_global ")


def outcome(text: str, *, fast: bool) -> Message | str:
    try:
        return parse_message(text, fast=fast)
    except ProtocolError as error:
        return f"ProtocolError: {error}"


def assert_same(text: str) -> None:
    """Both paths agree: the same message (types too: repr tells 0 from 0.0 and -0.0) or the
    same error."""
    fast, general = outcome(text, fast=True), outcome(text, fast=False)
    assert fast == general, text
    assert repr(fast) == repr(general), text


def test_recorded_messages_read_fast_as_the_general_parser_reads_them(transcripts) -> None:
    texts = [d.text for d in transcripts.all_received() if d.text.startswith(FAST_HEADS)]
    assert len(texts) > 100
    read = [text for text in texts if read_fast(text) is not None]
    assert len(read) >= 0.9 * len(texts)  # the rest: older protocol versions, long names
    for text in texts:
        assert_same(text)


# Numbers as the server writes them, and forms it does not (the fast path must refuse those or
# read them as the grammar does). `odd=False`: the server's forms only, which the fast path
# reads (about half the cases below are such).
valid_numbers = st.one_of(
    st.integers(-200, 8000).map(str),
    st.floats(-200, 200, allow_nan=False).map(lambda x: f"{x:.{abs(hash(x)) % 5}f}"),
    st.sampled_from(["-0", "0", "-0.0", "1e-05", "7E+02", "-3.5e-07"]),
)
odd_numbers = st.sampled_from(
    ["007", "-00", "+5", ".5", "5.", "1e999", "9" * 19, "-" + "9" * 18, "1_0", "nan", "\u0663"]
)
valid_ints = st.integers(0, 600).map(str)
odd_ints = st.sampled_from(["-0", "01", "1.0", "x"])


def pick(valid: st.SearchStrategy[str], odd: st.SearchStrategy[str], draw: st.DrawFn, odds: bool):
    return draw(st.one_of(valid, valid, valid, odd) if odds else valid)


@st.composite
def sense_bodies(draw: st.DrawFn, odds: bool) -> str:
    def n() -> str:
        return pick(valid_numbers, odd_numbers, draw, odds)

    def i() -> str:
        return pick(valid_ints, odd_ints, draw, odds)

    def one(valid: list[str], odd: list[str]) -> str:
        return draw(st.sampled_from(valid + odd if odds else valid))

    capacity = f" {n()}" if draw(st.booleans()) else ""
    speed_dir = f" {n()}" if draw(st.booleans()) else ""
    counts = "".join(
        f" ({name} {i()})"
        for name in BodyCounts.__dataclass_fields__  # the server's order
    )
    view = f"{one(['high', 'low'], ['12'])} {one(['normal', 'wide', 'narrow'], ['l'])}"
    target = one(["none", f"l {i()}", f"r {i()}"], ["x 3", "l"])
    collision = one(["none", "(ball)", "(player) (post)"], ["(wall)", "ball"])
    card = one(["none", "yellow", "red"], ["blue"])
    point = f" (focus_point {n()} {n()})" if draw(st.booleans()) else ""
    return (
        f"(sense_body {i()} (view_mode {view}) (stamina {n()} {n()}{capacity}) (speed {n()}"
        f"{speed_dir}) (head_angle {n()}){counts} (arm (movable {i()}) (expires {i()}) (target"
        f" {n()} {n()}) (count {i()})) (focus (target {target}) (count {i()})) (tackle (expires"
        f" {i()}) (count {i()})) (collision {collision}) (foul (charged {i()}) (card {card}))"
        f"{point})"
    )


@st.composite
def seen_objects(draw: st.DrawFn, global_view: bool, odds: bool) -> str:
    def values(*counts: int) -> str:
        count = draw(st.sampled_from(counts) if not odds else st.integers(1, 8))
        text = " ".join(pick(valid_numbers, odd_numbers, draw, odds) for _ in range(count))
        return text + " t" if odds and draw(st.booleans()) else text  # a flag on any object

    team = draw(st.sampled_from(['"Alpha"', '"Beta"', '""'] + (['"a b"', "Beta"] * odds)))
    unum = pick(valid_ints, odd_ints, draw, odds)
    kinds = ["landmark", "ball", "player"] + ["line", "unseen"] * (not global_view)
    kind = draw(st.sampled_from(kinds + ["other"] * odds))
    if kind == "landmark":
        name = draw(st.sampled_from([*LANDMARKS] + ["f zz", "flag c", "F"] * odds))
        return f"(({name}) {values(2) if global_view else values(2, 4)})"
    if kind == "line":
        return f"(({draw(st.sampled_from([*LINES] + ['l'] * odds))}) {values(2)})"
    if kind == "unseen":
        return f"(({draw(st.sampled_from(['F', 'G', 'B']))}) {values(2, 4)})"
    if kind == "ball":
        return f"((b) {values(4) if global_view else values(2, 4)})"
    if kind == "player":
        names = [f"p {team} {unum}", f"p {team} {unum} goalie"]
        if not global_view:
            names += ["p", "P", f"p {team}"]
        flags = draw(
            st.lists(st.sampled_from(["t", "k", "f", "y", "r"] + ["z"] * odds), max_size=2)
        )
        counts = (6, 7) if global_view else (2, 3, 4, 6, 7)
        name = draw(st.sampled_from(names + ["P 3"] * odds))
        return f"(({name}) {' '.join([values(*counts), *flags])})"
    return f"(({draw(st.sampled_from(['x', '(f c)', 'B B']))}) {values(2)})"


@st.composite
def views(draw: st.DrawFn, head: str, odds: bool) -> str:
    objects = draw(st.lists(seen_objects(head == "see_global", odds), max_size=12))
    time = pick(valid_ints, odd_ints, draw, odds)
    return f"({head} {time}{''.join(' ' + obj for obj in objects)})"


messages = st.one_of(
    *(
        strategy
        for odds in (False, True)
        for strategy in (sense_bodies(odds), views("see", odds), views("see_global", odds))
    )
)


@CASES
@given(text=messages)
def test_generated_messages(text: str) -> None:
    assert_same(text)


@CASES
@given(data=st.data())
def test_mutated_messages(data: st.DataObject) -> None:
    text = data.draw(messages)
    for _ in range(data.draw(st.integers(1, 3))):
        start = data.draw(st.integers(0, len(text)))
        end = data.draw(st.integers(start, min(len(text), start + 12)))
        inserted = data.draw(st.one_of(st.sampled_from(ODD_TOKENS), st.text(max_size=3)))
        text = text[:start] + inserted + text[end:]
    assert_same(text)


def test_the_servers_messages_take_the_fast_path() -> None:
    """What rcssserver 19 sends every cycle is read by the fast readers (else the speed-up
    would be lost without a failing test)."""
    sense_body = (
        "(sense_body 3 (view_mode high normal) (stamina 8000 0.88063 130600) (speed 0 -89)"
        " (head_angle 57) (kick 0) (dash 1) (turn 1) (say 0) (turn_neck 1) (catch 0) (move 1)"
        " (change_view 0) (change_focus 0) (arm (movable 0) (expires 0) (target 0 0) (count 0))"
        " (focus (target none) (count 0)) (tackle (expires 0) (count 0)) (collision none)"
        " (foul (charged 0) (card none)) (focus_point 0 0))"
    )
    see = (
        '(see 5 ((f c) 10 -31 -0.2 -0.9) ((g r) 60.9 -5) ((b) 10 -31 -0.2 -0.9) ((p "Beta") 60.3'
        ' -5) ((p "Beta" 2 goalie) 9.5 3 0 0 10 20 k) ((l r) 60.9 90))'
    )
    see_global = (
        "(see_global 8 ((g r) 52.5 0) ((g l) -52.5 0) ((b) -0.377508 40.7814 -0.154717 1.8012)"
        ' ((p "Alpha" 1 goalie) 0 -20 0 0 0 0) ((p "Beta" 1) 3 -37 0 0 0 0 45 t))'
    )
    for text in (sense_body, see, see_global):
        assert read_fast(text) is not None, text
        assert_same(text)
