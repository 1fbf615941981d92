"""`run_guarded`: a test's child process run to the end, with a timeout that only guards
against a hang.

The tests that start a Ray cluster, a sweep or a training of their own take one to four
minutes on an idle 2-core machine and several times that when other jobs hold both cores,
so their timeouts are set far above what they need (`HANG_S` and the like): a slow machine
makes them slower, never red. When one does run out, the failure says how long it ran and
how its output ended, so a hang can be told from a machine that was merely slow.
"""

from __future__ import annotations

import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest

HANG_S = 1200.0  # a child that takes this long has hung (or the machine is unusable)


def run_guarded(
    command: Sequence[str | Path], *, timeout: float = HANG_S, **kwargs: Any
) -> subprocess.CompletedProcess[str]:
    """`subprocess.run(command, capture_output=True, text=True, timeout=timeout, **kwargs)`;
    past `timeout`, a test failure with the end of the child's stdout and stderr."""
    try:
        return subprocess.run(
            [str(c) for c in command], capture_output=True, text=True, timeout=timeout, **kwargs
        )
    except subprocess.TimeoutExpired as expired:
        pytest.fail(
            f"{' '.join(str(c) for c in command)[:300]} still ran after {timeout:.0f} s; "
            f"its stdout ended: {_tail(expired.stdout)!r}; its stderr ended: "
            f"{_tail(expired.stderr)!r}"
        )


def _tail(output: str | bytes | None, size: int = 2000) -> str:
    if output is None:
        return ""
    text = output.decode(errors="replace") if isinstance(output, bytes) else output
    return text[-size:]
