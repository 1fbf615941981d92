"""Fuzzing parse_message: mutated transcript lines, mutated parse trees, random S-expressions
and random bytes either parse or raise ProtocolError, never anything else.

ProtocolError raised by parse_message's last-resort net (which wraps an unexpected IndexError,
TypeError, ...) counts as a failure too: it would mean a parser bug. The long run is
`python benchmarks/fuzz_rcss_parser.py` (100,000+ cases); here a few thousand keep CI fast.
"""

from __future__ import annotations

import typing

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rcss_bridge.messages import Message
from rcss_bridge.protocol import parse_message
from rcss_bridge.sexp import CLIP_CHARS, ProtocolError, Quoted, SExpr, parse_sexp, to_text

MESSAGE_TYPES = typing.get_args(Message)
FUZZ = settings(
    max_examples=800,
    deadline=None,
    derandomize=True,  # the same cases on every CI run; the benchmark script explores more
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
# Words the parsers look for, so random trees reach deep into them.
_WORD_TEXT = (
    "see sense_body hear fullstate see_global ok init reconnect think score error warning clang "
    "server_param player_param player_type change_player_type look check_ball team_names team "
    "f g l b p F G B P c t r goalie referee our opp self k y view_mode stamina speed head_angle "
    "arm movable expires target count focus tackle collision none ball player foul charged card "
    "yellow red focus_point pmode vmode score ver id play_on kick_off_l goal_l_1 high normal"
)
WORDS = _WORD_TEXT.split()
ODD_TOKENS = ('"', "(", ")", "1e999", "-", "nan", "-inf", "\u0663", "9" * 30, "1_0", "\x00", " ")


def check(text: str | bytes) -> None:
    """`parse_message(text)` returns a message or raises a deliberate ProtocolError."""
    failure: ProtocolError | None = None
    try:
        message = parse_message(text)
    except ProtocolError as error:
        failure = error
    if failure is None:
        assert isinstance(message, MESSAGE_TYPES)
        return
    assert failure.__cause__ is None or isinstance(failure.__cause__, UnicodeDecodeError), failure
    assert len(failure.text) <= CLIP_CHARS + 3


atoms = st.one_of(
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(WORDS),
    st.text(max_size=6),
    st.text(max_size=6).map(Quoted),
)
trees: st.SearchStrategy[SExpr] = st.recursive(
    atoms, lambda children: st.lists(children, max_size=6), max_leaves=30
)


@FUZZ
@given(data=st.data())
def test_mutated_transcript_lines(transcripts, data):
    text = data.draw(st.sampled_from([d.text for d in transcripts.all_received()]))
    for _ in range(data.draw(st.integers(1, 4))):
        start = data.draw(st.integers(0, len(text)))
        end = data.draw(st.integers(start, min(len(text), start + 40)))
        operation = data.draw(st.sampled_from(["truncate", "delete", "duplicate", "insert"]))
        if operation == "truncate":
            text = text[:start]
        elif operation == "delete":
            text = text[:start] + text[end:]
        elif operation == "duplicate":
            text = text[:end] + text[start:end] + text[end:]
        else:
            inserted = data.draw(st.one_of(st.sampled_from(ODD_TOKENS), st.text(max_size=4)))
            text = text[:start] + inserted + text[start:]
    check(text)


@FUZZ
@given(data=st.data())
def test_mutated_parse_trees(transcripts, data):
    text = data.draw(st.sampled_from([d.text for d in transcripts.all_received()]))
    expr = parse_sexp(text)
    for _ in range(data.draw(st.integers(1, 3))):
        node = expr
        while isinstance(node, list) and node and data.draw(st.booleans()):  # walk down a while
            child = node[data.draw(st.integers(0, len(node) - 1))]
            if not isinstance(child, list):
                break
            node = child
        if not isinstance(node, list) or not node:
            continue
        index = data.draw(st.integers(0, len(node) - 1))
        operation = data.draw(st.sampled_from(["replace", "delete", "duplicate", "insert"]))
        if operation == "replace":
            node[index] = data.draw(trees)
        elif operation == "delete":
            del node[index]
        elif operation == "duplicate":
            node.insert(index, node[index])
        else:
            node.insert(index, data.draw(trees))
    check(to_text(expr))


@FUZZ
@given(head=st.sampled_from(WORDS), body=st.lists(trees, max_size=8))
def test_random_s_expressions(head, body):
    check(to_text([head, *body]))


@FUZZ
@given(st.one_of(st.binary(max_size=60), st.text(max_size=60)))
def test_random_bytes_and_text(raw):
    check(raw)
