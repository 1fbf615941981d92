"""The recorded rcssserver 19 transcripts in tests/fixtures/rcss (see its README.md), served by
the session fixture `transcripts`.

A transcript line is a comment (`# ...`), a datagram the recorded client sent (`> ...`), or a
datagram it received (anything else, verbatim without the server's trailing NUL).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import pytest

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "rcss"
SENT_PREFIX = "> "


@dataclass(frozen=True)
class Datagram:
    transcript: str
    line: int  # 1-based line number in the file
    text: str
    sent: bool

    def where(self) -> str:
        return f"{self.transcript}:{self.line}"


@functools.cache
def read_transcript(name: str) -> tuple[Datagram, ...]:
    """Every datagram of one transcript, in file order."""
    datagrams = []
    lines = (FIXTURES / name).read_text(encoding="utf-8").splitlines()
    for number, line in enumerate(lines, start=1):
        if not line or line.startswith("#"):
            continue
        sent = line.startswith(SENT_PREFIX)
        text = line[len(SENT_PREFIX) :] if sent else line
        datagrams.append(Datagram(name, number, text, sent))
    return tuple(datagrams)


class Transcripts:
    """Read access to the transcript files by name (e.g. "player_cycles.txt")."""

    names = tuple(sorted(path.name for path in FIXTURES.glob("*.txt")))

    def read(self, name: str) -> tuple[Datagram, ...]:
        return read_transcript(name)

    def received(self, name: str) -> list[str]:
        return [d.text for d in self.read(name) if not d.sent]

    def sent(self, name: str) -> list[str]:
        return [d.text for d in self.read(name) if d.sent]

    def all_received(self) -> list[Datagram]:
        return [d for name in self.names for d in self.read(name) if not d.sent]

    def all_sent(self) -> set[str]:
        return {text for name in self.names for text in self.sent(name)}

    def first(self, name: str, prefix: str) -> str:
        """The first received line of `name` that starts with `prefix`."""
        return next(text for text in self.received(name) if text.startswith(prefix))


@pytest.fixture(scope="session")
def transcripts() -> Transcripts:
    assert len(Transcripts.names) == 10, f"expected the 10 transcripts in {FIXTURES}"
    return Transcripts()
