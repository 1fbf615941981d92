"""What the parser's fuzzers share (`tests/rcss_bridge/test_fuzz_protocol.py`, the CI run, and
`benchmarks/fuzz_rcss_parser.py`, the long one): the words random trees are built from, the
odd tokens spliced into text, and the rule that judges one case.

    outcome, error = judge(text)   # "message", "protocol_error" or "net"; other errors raise

A case passes when `parse_message` returns a message or refuses it with a deliberate
`ProtocolError`. A ProtocolError that `parse_message`'s last-resort handler made out of an
unexpected exception (its `__cause__` is set, and is not a UTF-8 decoding error) is "net":
a parser bug all the same. Any other exception escapes `judge`: a crash.
"""

from __future__ import annotations

import typing
from typing import Final, Literal

from rcss_bridge.protocol.messages import Message
from rcss_bridge.protocol.parse import parse_message
from rcss_bridge.protocol.sexp import ProtocolError

Outcome = Literal["message", "protocol_error", "net"]
MESSAGE_TYPES: Final = typing.get_args(Message)
_WORD_TEXT = (
    "see sense_body hear fullstate see_global ok init reconnect think score error warning clang "
    "server_param player_param player_type change_player_type look check_ball team_names team "
    "f g l b p F G B P c t r goalie referee our opp self k y view_mode stamina speed head_angle "
    "arm movable expires target count focus tackle collision none ball player foul charged card "
    "yellow red focus_point pmode vmode score ver id play_on kick_off_l goal_l_1 high normal"
)
WORDS: Final = tuple(_WORD_TEXT.split())  # the parsers look for these: trees reach deep
ODD_TOKENS: Final = (
    '"',
    "(",
    ")",
    "1e999",
    "-",
    "nan",
    "-inf",
    "\u0663",
    "9" * 30,
    "1_0",
    "\x00",
    " ",
)


def judge(text: str | bytes) -> tuple[Outcome, ProtocolError | None]:
    """How `parse_message(text)` ended, with the ProtocolError it raised (if it did)."""
    try:
        message = parse_message(text)
    except ProtocolError as error:
        cause = error.__cause__
        deliberate = cause is None or isinstance(cause, UnicodeDecodeError)
        return ("protocol_error" if deliberate else "net"), error
    if not isinstance(message, MESSAGE_TYPES):
        raise TypeError(f"parse_message returned a {type(message).__name__}, not a Message")
    return "message", None
