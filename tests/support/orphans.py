"""Processes left behind: whether a pid still runs, and what a killed server owner leaves."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

OWNER = """\
import sys, time
from rcss_bridge.server.process import RcssServer, ServerConfig
server = RcssServer(ServerConfig(binary=sys.argv[1] or None))
server.start()
print(server.pid, server._workdir, flush=True)
time.sleep(600)
"""
TEAM_OWNER = """\
import sys, time
from rcss_bridge.server.external import ExternalTeam
from rcss_bridge.server.process import ServerPorts
team = ExternalTeam(sys.argv[1], name="away", size=1)
team.launch(ServerPorts(6100, 6101, 6102))
print(team.pgid, team._workdir, flush=True)
time.sleep(600)
"""


@dataclass(frozen=True)
class Left:
    """What a SIGKILLed owner left behind after the wait: processes running, its folder."""

    running: bool
    folder: bool


def running(pid: int) -> bool:
    """Whether `pid` runs; a zombie counts as gone (in a container nobody may reap it)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def what_a_killed_owner_leaves(binary: str | None, timeout_s: float = 10.0) -> Left:
    """Start a server (`binary`, None: rcssserver from PATH) in a child process, SIGKILL the
    child, and say what is left `timeout_s` later: the server running, its folder (both
    are removed then)."""
    return _killed_owner(OWNER, binary or "", alive=running, timeout_s=timeout_s)


def what_a_killed_team_owner_leaves(script: str, timeout_s: float = 10.0) -> Left:
    """The same for an external team's start script: its process group, its folder."""
    return _killed_owner(TEAM_OWNER, script, alive=group_running, timeout_s=timeout_s)


def group_running(pgid: int) -> bool:
    """Whether a process of group `pgid` runs (zombies count as gone)."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            return True
    return False


def _killed_owner(code: str, arg: str, *, alive, timeout_s: float) -> Left:
    owner = subprocess.Popen([sys.executable, "-c", code, arg], stdout=subprocess.PIPE, text=True)
    assert owner.stdout is not None
    pid_text, folder_text = owner.stdout.readline().split()
    pid, folder = int(pid_text), Path(folder_text)
    try:
        assert alive(pid), "it did not start"
        assert folder.is_dir()
        owner.kill()
        owner.wait()
        deadline = time.monotonic() + timeout_s
        while (alive(pid) or folder.exists()) and time.monotonic() < deadline:
            time.sleep(0.05)
        return Left(running=alive(pid), folder=folder.exists())
    finally:
        owner.kill()
        owner.wait()
        if alive(pid):  # what the check found left: killed here
            kill = os.killpg if alive is group_running else os.kill
            with contextlib.suppress(ProcessLookupError):
                kill(pid, signal.SIGKILL)
        shutil.rmtree(folder, ignore_errors=True)
