"""Fuzzing parse_message: mutated transcript lines, mutated parse trees, random S-expressions
and random bytes either parse or raise ProtocolError, never anything else.

ProtocolError raised by parse_message's last-resort net (which wraps an unexpected IndexError,
TypeError, ...) counts as a failure too: it would mean a parser bug. The long run is
`python benchmarks/fuzz_rcss_parser.py` (100,000+ cases); here 250 cases a test keep CI fast.
"""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rcss_bridge.fuzzing import ODD_TOKENS, WORDS, judge
from rcss_bridge.protocol.sexp import CLIP_CHARS, Quoted, SExpr, parse_sexp, to_text

FUZZ = settings(
    max_examples=250,
    deadline=None,
    derandomize=True,  # the same cases on every CI run; the benchmark script explores more
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def check(text: str | bytes) -> None:
    """`parse_message(text)` returns a message or raises a deliberate ProtocolError."""
    outcome, error = judge(text)
    assert outcome != "net", error
    if error is not None:
        assert len(error.text) <= CLIP_CHARS + 3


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


def test_the_judge_tells_a_parser_bug_from_a_refusal(monkeypatch) -> None:
    from rcss_bridge.protocol import parse as protocol

    assert judge("(think)")[0] == "message"
    assert judge("(see 12")[0] == "protocol_error"  # unbalanced: refused on purpose
    assert judge(b"\xff")[0] == "protocol_error"  # not UTF-8

    def buggy(expr):
        raise IndexError("a parser bug")

    monkeypatch.setitem(protocol._PARSERS, "think", buggy)
    outcome, error = judge("(think)")
    assert outcome == "net"
    assert isinstance(error.__cause__, IndexError)
