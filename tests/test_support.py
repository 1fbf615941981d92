"""The shared test helpers of `tests/support` that decide whether a test passes."""

from __future__ import annotations

import sys

import pytest
from subprocesses import run_guarded

SLOW = "import sys, time; print('started', flush=True); print('working', file=sys.stderr, flush=True); time.sleep(30)"  # noqa: E501


def test_a_child_that_finishes_is_returned_as_it_ran() -> None:
    done = run_guarded([sys.executable, "-c", "print('ok'); raise SystemExit(3)"], timeout=60)
    assert (done.returncode, done.stdout) == (3, "ok\n")


def test_a_child_past_its_guard_fails_the_test_with_how_its_output_ended() -> None:
    with pytest.raises(pytest.fail.Exception) as failed:
        run_guarded([sys.executable, "-c", SLOW], timeout=3)
    message = str(failed.value)
    assert "still ran after 3 s" in message
    assert "its stdout ended: 'started\\n'" in message
    assert "its stderr ended: 'working\\n'" in message
