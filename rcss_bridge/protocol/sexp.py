"""S-expressions of the rcssserver text protocol: tokenizer, parser and writer.

Every datagram the server sends is one S-expression such as

    (see 12 ((f c) 42.5 -11) ((p "Beta" 1 goalie) 9 0 0 0 0 0) ((b) 44.7 -11))

`parse_sexp` turns it into nested Python lists of atoms:

| text                       | atom                        |
|----------------------------|-----------------------------|
| `12`, `-3`                 | `int`                       |
| `42.5`, `-0.5`, `7e-05`    | `float` (always finite)     |
| `see`, `goalie`, `f`       | `str` (a symbol)            |
| `"Beta"`, `"our team"`     | `Quoted`, a `str` subclass  |

so the message above becomes
`["see", 12, [["f", "c"], 42.5, -11], [["p", Quoted("Beta"), 1, "goalie"], 9, 0, 0, 0, 0, 0], ...]`.
Tell symbols from quoted strings with `type(atom) is str`. Quoted strings have no escapes (the
server never sends a `"` inside one). The parser keeps its own stack, so any nesting depth is
fine, and every malformed input raises `ProtocolError`, a `ValueError`, and nothing else.
"""

from __future__ import annotations

import re
from typing import TypeAlias

CLIP_CHARS = 160  # how much of an offending message a ProtocolError keeps


class ProtocolError(ValueError):
    """A message that does not follow the protocol; callers log it and skip the message.

    `reason` says what is wrong, `text` holds the start of the offending message (clipped to
    `CLIP_CHARS` characters) or is empty when the failure is not tied to a message.
    """

    def __init__(self, reason: str, text: str = "") -> None:
        self.reason = reason
        self.text = clip(text)
        super().__init__(f"{reason}: {self.text!r}" if text else reason)


class Quoted(str):
    """A double-quoted string atom such as `"Alpha"`; plain `str` atoms are symbols."""

    __slots__ = ()

    def __repr__(self) -> str:
        return f"Quoted({str.__repr__(self)})"


Atom: TypeAlias = int | float | str
SExpr: TypeAlias = Atom | list["SExpr"]

# Tokens: a parenthesis, a double-quoted string (the closing quote may be missing, which is an
# error), or a run of anything else (an atom). Only whitespace lies between tokens.
_TOKEN_RE = re.compile(r'[()]|"[^"]*"?|[^\s()"]+')
_NUMBER_START = frozenset("+-.0123456789")
_MAX_INT_CHARS = 18  # longer digit runs are read as floats, keeping int() cheap


def clip(text: str, limit: int = CLIP_CHARS) -> str:
    """The first `limit` characters of `text`, with an ellipsis when it was longer."""
    return text if len(text) <= limit else text[:limit] + "..."


def parse_sexps(text: str) -> list[list[SExpr]]:
    """All top-level lists in `text`, in order (e.g. the commands of `(dash 50)(done)`).

    Atom grammar: a number is ASCII `[-+]?(digits[.digits]|.digits)([eE][-+]?digits)?` ending at a
    delimiter; it is an `int` when it has no `.`, `e` or `E` and at most 18 characters, else a
    `float`. Any other atom is a symbol. Raises `ProtocolError` on unbalanced parentheses, an
    unterminated string, a number that overflows to infinity or an atom outside every list.
    """
    roots: list[list[SExpr]] = []
    stack: list[list[SExpr]] = []
    current: list[SExpr] | None = None
    ascii_text = text.isascii()
    number_start = _NUMBER_START
    for token in _TOKEN_RE.findall(text):
        first = token[0]
        if first in number_start and current is not None:
            # int() and float() accept a little more than the grammar: underscores and
            # non-ASCII digits stay symbols, and a ValueError (`-`, `1abc`, `-inf`) means a symbol.
            if "_" in token or not (ascii_text or token.isascii()):
                current.append(token)
                continue
            value: int | float
            try:
                if len(token) > _MAX_INT_CHARS or "." in token or "e" in token or "E" in token:
                    value = float(token)
                else:
                    value = int(token)
            except ValueError:
                current.append(token)
                continue
            if value - value != 0:  # inf or nan; only an overflow such as 1e999 gets here
                raise ProtocolError("number overflows to infinity", text)
            current.append(value)
        elif first == "(":
            fresh: list[SExpr] = []
            if current is None:
                roots.append(fresh)
            else:
                current.append(fresh)
                stack.append(current)
            current = fresh
        elif first == ")":
            if current is None:
                raise ProtocolError("unbalanced ')'", text)
            current = stack.pop() if stack else None
        elif current is None:
            raise ProtocolError("atom outside a list", text)
        elif first == '"':
            if len(token) < 2 or token[-1] != '"':
                raise ProtocolError("unterminated string", text)
            current.append(Quoted(token[1:-1]))
        else:
            current.append(token)
    if current is not None:
        raise ProtocolError("unbalanced '('", text)
    return roots


def parse_sexp(text: str) -> list[SExpr]:
    """The single list that makes up `text`; `ProtocolError` if there is not exactly one."""
    roots = parse_sexps(text)
    if len(roots) != 1:
        raise ProtocolError(f"expected one S-expression, found {len(roots)}", text)
    return roots[0]


def format_atom(atom: Atom) -> str:
    """The text of one atom; `Quoted` strings get their quotes back, floats their shortest form."""
    if isinstance(atom, Quoted):
        return f'"{atom}"'
    if isinstance(atom, float):
        return repr(atom)
    return str(atom)


def to_text(expr: SExpr) -> str:
    """Write an S-expression back as text (iteratively, so any depth is fine).

    >>> to_text(["hear", 3, "referee", "play_on"])
    '(hear 3 referee play_on)'
    """
    if not isinstance(expr, list):
        return format_atom(expr)
    parts: list[str] = []
    # Each frame is (list, index of the next child); a closing ')' is written when it is done.
    frames: list[tuple[list[SExpr], int]] = [(expr, 0)]
    parts.append("(")
    while frames:
        node, index = frames.pop()
        if index == len(node):
            parts.append(")")
            continue
        if index > 0:
            parts.append(" ")
        frames.append((node, index + 1))
        child = node[index]
        if isinstance(child, list):
            parts.append("(")
            frames.append((child, 0))
        else:
            parts.append(format_atom(child))
    return "".join(parts)


# Typed access to parsed values; each raises ProtocolError naming what was expected.


def describe(value: SExpr) -> str:
    """A short text of `value` for error messages."""
    return clip(to_text(value), 40)


def as_int(value: SExpr) -> int:
    if type(value) is int:
        return value
    raise ProtocolError(f"expected an integer, got {describe(value)}")


def as_float(value: SExpr) -> float:
    if isinstance(value, int | float):
        return float(value)
    raise ProtocolError(f"expected a number, got {describe(value)}")


def as_symbol(value: SExpr) -> str:
    if type(value) is str:
        return value
    raise ProtocolError(f"expected a symbol, got {describe(value)}")


def as_text(value: SExpr) -> str:
    """A symbol or a quoted string, as a plain `str`."""
    if isinstance(value, str):
        return str(value)
    raise ProtocolError(f"expected a name, got {describe(value)}")


def as_list(value: SExpr) -> list[SExpr]:
    if type(value) is list:
        return value
    raise ProtocolError(f"expected a list, got {describe(value)}")


def expect_len(items: list[SExpr], length: int, form: str) -> None:
    if len(items) != length:
        raise ProtocolError(f"expected {form}")


def named_items(args: list[SExpr], where: str) -> dict[str, list[SExpr]]:
    """`(NAME VALUE...)` items by name, each with its values as a list.

    >>> named_items([["movable", 0], ["target", 10, 43]], "arm")
    {'movable': [0], 'target': [10, 43]}
    """
    items: dict[str, list[SExpr]] = {}
    for item in args:
        item = as_list(item)
        if not item:
            raise ProtocolError(f"empty item in {where}")
        items[as_symbol(item[0])] = item[1:]
    return items


def named_int(items: dict[str, list[SExpr]], name: str) -> int:
    """The single integer of item `name` in `named_items` output (0 if it is missing)."""
    value = items.get(name, [0])
    expect_len(value, 1, f"({name} N)")
    return as_int(value[0])
