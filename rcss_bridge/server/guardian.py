"""What a killed trainer leaves behind, cleaned up as it dies.

A server runs under `setpriv --pdeathsig TERM` and dies with the trainer, but its private
folder stays; an external team's start script runs in a session of its own (its players
must outlive the script), so its players stay too. `guard` starts a small watcher beside
each, itself under `setpriv --pdeathsig TERM`: when the trainer dies, however it dies
(SIGKILL included), the watcher gets SIGTERM, stops the process group it was given (SIGTERM,
then SIGKILL) and removes the folder. `release` ends a watcher without cleaning up, once the
server or team was stopped normally.

    watcher = guard(workdir, pgid=team_pgid)    # None where setpriv is not installed
    ...
    release(watcher)
"""

from __future__ import annotations

import logging
import os
import select
import shutil
import signal
import subprocess
import sys
from functools import cache

logger = logging.getLogger(__name__)

STOP_GRACE_S = 2.0  # between the watcher's SIGTERM and SIGKILL to the group

# run with `python -S` (no site: a few MB and milliseconds); argv: pgid ("" for none), folder,
# the pid of the process it watches; it says "armed" on stdout once its handlers are in place
_WATCHER = f"""
import os, shutil, signal, sys, time
pgid, folder, owner = int(sys.argv[1] or 0), sys.argv[2], int(sys.argv[3])
def clean_up(*_):
    for sig in (signal.SIGTERM, signal.SIGKILL) if pgid else ():
        try:
            os.killpg(pgid, sig)
        except (ProcessLookupError, PermissionError):
            break
        deadline = time.monotonic() + {STOP_GRACE_S}
        while time.monotonic() < deadline:
            try:
                os.killpg(pgid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.05)
    shutil.rmtree(folder, ignore_errors=True)
    os._exit(0)
signal.signal(signal.SIGTERM, clean_up)
signal.signal(signal.SIGUSR1, lambda *_: os._exit(0))
signal.signal(signal.SIGINT, signal.SIG_IGN)
if os.getppid() != owner:  # it died before the kernel could be told to signal us
    clean_up()
print("armed", flush=True)
while True:
    signal.pause()
"""
ARM_TIMEOUT_S = 10.0  # how long `guard` waits for its watcher to be armed


@cache
def orphan_guard() -> tuple[str, ...]:
    """The command prefix that ends a child with SIGTERM when the thread that started it
    ends (`setpriv --pdeathsig TERM --`), or () where `setpriv` is not installed."""
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        logger.info("setpriv not found: servers of a killed trainer will keep running")
        return ()
    return (setpriv, "--pdeathsig", "TERM", "--")


def guard(workdir: str, *, pgid: int | None = None) -> subprocess.Popen[bytes] | None:
    """A watcher that, when this thread's process dies, stops process group `pgid` (if
    given) and removes `workdir`, armed when this returns; None where `setpriv` is missing
    (nothing is cleaned up after a killed trainer there)."""
    prefix = orphan_guard()
    if not prefix:
        return None
    watcher = subprocess.Popen(
        [*prefix, sys.executable, "-S", "-c", _WATCHER, str(pgid or ""), workdir, str(os.getpid())],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # a Ctrl-C to the trainer's group is the trainer's to handle
    )
    # until its handlers are in place a SIGTERM would end it without cleaning up: wait
    assert watcher.stdout is not None
    armed, _, _ = select.select([watcher.stdout], [], [], ARM_TIMEOUT_S)
    if not armed or not watcher.stdout.readline().startswith(b"armed"):
        logger.warning("the watcher of %s did not start: nothing cleans up after a kill", workdir)
    watcher.stdout.close()
    return watcher


def release(watcher: subprocess.Popen[bytes] | None) -> None:
    """End `watcher` without its clean-up (what it guarded was stopped normally)."""
    if watcher is None or watcher.poll() is not None:
        return
    watcher.send_signal(signal.SIGUSR1)
    try:
        watcher.wait(5.0)
    except subprocess.TimeoutExpired:
        watcher.kill()
        watcher.wait()
