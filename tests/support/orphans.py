"""Processes left behind: whether a pid still runs, and what a killed server owner leaves."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

OWNER = """\
import sys, time
from rcss_bridge.server.process import RcssServer, ServerConfig
server = RcssServer(ServerConfig(binary=sys.argv[1] or None))
server.start()
print(server.pid, flush=True)
time.sleep(600)
"""


def running(pid: int) -> bool:
    """Whether `pid` runs; a zombie counts as gone (in a container nobody may reap it)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def server_outlives_a_killed_owner(binary: str | None, timeout_s: float = 10.0) -> bool:
    """Start a server (`binary`, None: rcssserver from PATH) in a child process, SIGKILL the
    child, and say whether the server still runs `timeout_s` later (it is killed then)."""
    owner = subprocess.Popen(
        [sys.executable, "-c", OWNER, binary or ""], stdout=subprocess.PIPE, text=True
    )
    assert owner.stdout is not None
    pid = int(owner.stdout.readline())
    try:
        assert running(pid), "the server did not start"
        owner.kill()
        owner.wait()
        deadline = time.monotonic() + timeout_s
        while running(pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        return running(pid)
    finally:
        owner.kill()
        owner.wait()
        if running(pid):
            os.kill(pid, signal.SIGKILL)
