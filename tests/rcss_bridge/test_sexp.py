"""The S-expression tokenizer/parser against hand-written cases, a reference grammar and the
recorded transcripts."""

from __future__ import annotations

import doctest
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rcss_bridge.protocol import commands, landmarks, playmodes, sexp
from rcss_bridge.protocol.sexp import (
    CLIP_CHARS,
    ProtocolError,
    Quoted,
    parse_sexp,
    parse_sexps,
    to_text,
)


def test_see_message_becomes_nested_lists_of_typed_atoms():
    expr = parse_sexp('(see 12 ((f c) 42.5 -11) ((p "Beta" 1 goalie) 9 0 -0 -0.5) ((b) 7e-05 3))')
    assert expr == [
        "see",
        12,
        [["f", "c"], 42.5, -11],
        [["p", "Beta", 1, "goalie"], 9, 0, 0, -0.5],
        [["b"], 7e-05, 3],
    ]
    team = expr[3][0][1]  # type: ignore[index]
    assert type(team) is Quoted
    assert team == "Beta"
    assert type(expr[0]) is str  # a symbol
    assert [type(atom) for atom in expr[2][1:]] == [float, int]  # type: ignore[index]


@pytest.mark.parametrize(
    ("token", "atom"),
    [
        ("42", 42),
        ("-7", -7),
        ("+5", 5),
        ("-0", 0),
        ("007", 7),
        ("42.5", 42.5),
        ("-0.232", -0.232),
        ("1.", 1.0),
        (".5", 0.5),
        ("-7.32574e-05", -7.32574e-05),
        ("9.51523E+05", 951523.0),
        ("1234567890123456789", 1.234567890123456789e18),  # 19 characters: read as a float
        ("12abc", "12abc"),
        ("-", "-"),
        ("1.5.5", "1.5.5"),
        ("1_000", "1_000"),  # int() would accept the underscore; the grammar does not
        ("\u0663", "\u0663"),  # an Arabic-Indic digit 3: int() would read it
        ("1\u0663", "1\u0663"),
        ("-inf", "-inf"),
        ("nan", "nan"),
        ("0x10", "0x10"),
        ("e5", "e5"),
    ],
)
def test_atoms_follow_the_grammar(token, atom):
    parsed = parse_sexp(f"(x {token})")[1]
    assert parsed == atom
    assert type(parsed) is type(atom)


def test_quoted_strings_keep_spaces_and_may_be_empty():
    assert parse_sexp('(hear 5 30 our 3 "our team") ') == ["hear", 5, 30, "our", 3, "our team"]
    assert parse_sexp('(fixed_teamname_l "")')[1] == Quoted("")
    assert parse_sexp('(a "(not a list)")') == ["a", "(not a list)"]


def test_whitespace_and_adjacent_lists():
    assert parse_sexp("  (a\t(b 1)(c 2)\n)  ") == ["a", ["b", 1], ["c", 2]]
    assert parse_sexp("(a())") == ["a", []]


def test_parse_sexps_splits_packed_commands():
    assert parse_sexps("(dash 50)(done)") == [["dash", 50], ["done"]]
    assert parse_sexps("") == []


def test_deep_nesting_needs_no_recursion():
    depth = 200_000
    text = "(" * depth + "x" + ")" * depth
    expr = parse_sexp(text)
    assert to_text(expr) == text
    with pytest.raises(ProtocolError):
        parse_sexp("(" * depth)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("(a (b 1)", "unbalanced '('"),
        ("(a))", "unbalanced ')'"),
        (")(", "unbalanced ')'"),
        ('(say "hello)', "unterminated string"),
        ("(a 1e999)", "overflows"),
        ("(a " + "9" * 400 + ")", "overflows"),
        ("hello", "atom outside a list"),
        ('(a) "b"', "atom outside a list"),
        ("(a) (b)", "expected one S-expression, found 2"),
        ("", "found 0"),
        ("   ", "found 0"),
    ],
)
def test_malformed_text_raises_protocol_error(text, reason):
    with pytest.raises(ProtocolError, match=re.escape(reason)):
        parse_sexp(text)


def test_protocol_error_is_a_value_error_with_clipped_text():
    long = "(a " + "b " * 500
    with pytest.raises(ValueError, match="unbalanced") as info:
        parse_sexp(long)
    error = info.value
    assert isinstance(error, ProtocolError)
    assert error.text == long[:CLIP_CHARS] + "..."
    assert error.reason == "unbalanced '('"


def test_to_text_writes_quotes_and_shortest_floats():
    assert to_text(["say", Quoted("our team"), 1.5, -0.232, 7, ["b"]]) == (
        '(say "our team" 1.5 -0.232 7 (b))'
    )


def test_every_received_line_round_trips(transcripts):
    datagrams = transcripts.all_received()
    assert len(datagrams) > 400
    for datagram in datagrams:
        expr = parse_sexp(datagram.text)
        assert parse_sexp(to_text(expr)) == expr, datagram.where()


# A reference reading of one atom, straight from the documented grammar.
_NUMBER = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


def reference_atom(token: str) -> int | float | str:
    if _NUMBER.fullmatch(token) is None:
        return token
    if len(token) <= 18 and not any(mark in token for mark in ".eE"):
        return int(token)
    return float(token)


@settings(max_examples=1500, deadline=None)
@given(st.text(alphabet="0123456789+-.eE_x\u0663\u00b2", min_size=1, max_size=24))
def test_number_reading_matches_the_reference_grammar(token):
    expected = reference_atom(token)
    if isinstance(expected, float) and expected in (float("inf"), float("-inf")):
        with pytest.raises(ProtocolError):
            parse_sexp(f"(x {token})")
        return
    parsed = parse_sexp(f"(x {token})")[1]
    assert parsed == expected
    assert type(parsed) is type(expected)


@pytest.mark.parametrize("module", [sexp, commands, playmodes, landmarks])
def test_docstring_examples(module):
    assert doctest.testmod(module).failed == 0
