"""SIGINT and SIGTERM during a run: the first stops it after the update in progress, saved;
a second stops it at once.

    with Interrupts() as interrupts:
        runner.run(iterations, stop=lambda: interrupts.requested)   # may raise Interrupted
"""

from __future__ import annotations

import logging
import signal
import threading
from types import FrameType
from typing import Any

log = logging.getLogger(__name__)

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(Exception):
    """A second stop signal: the run stops at once, in the middle of what it was doing."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class ProcessesStopped(RuntimeError):
    """The run's own processes stopped under it after a stop was asked (a SIGTERM sent to
    the whole process group reaches the embedded Ray cluster's processes too)."""


class Interrupts:
    """SIGINT and SIGTERM while the `with` block runs: the first is remembered (`signum`;
    the loop stops after the update in progress), a second raises `Interrupted`. Outside
    the main thread, where Python cannot handle signals, it does nothing."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is not None:
            raise Interrupted(signum)
        self.signum = signum
        log.warning(
            "%s: stopping after the update in progress and saving it (again to stop at once)",
            signal.Signals(signum).name,
        )

    def __enter__(self) -> Interrupts:
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}
