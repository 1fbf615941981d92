"""RoboCup teams that are programs of their own (helios-base / agent2d, Cyrus2D, ...), started
by their start script against one side of a bridge game's server.

    team = ExternalTeam("/opt/helios-base/src/start.sh", name="away", size=11)
    team.launch(server.ports)   # start.sh -h 127.0.0.1 -p PLAYER_PORT -P OLCOACH_PORT -t away
    ...                         # SyncClients.connect(..., guest=...) waits for its players
    team.stop()                 # every process the script started, and its files

The script runs in its own folder (base teams find their formations and configs relative to
it) with the options of helios-base's `start.sh`: `-h HOST -p PORT -P OLCOACH_PORT -t NAME`,
plus `-n N` for a team of fewer than 11 players. It may return at once (helios-base's does,
leaving its players running) or stay: it gets a new session, and `stop` sends SIGTERM, then
SIGKILL, to every process of that session's group, whichever still runs. What the script and
its players print goes to one file in a private temporary folder (`output_tail`).

The bridge's servers run in synchronous mode: a cycle ends when every connected client has
sent `(done)`, and the server exits after 20 cycles in a row in which one took longer than
1.25 s. Teams built on librcsc (helios-base, Cyrus2D) play that mode; a team that does not will
stall every cycle. `EXTERNAL_PREFIX` (`ext=`, or `ext:`, which Hydra's command line takes
without quotes) marks such a team where a scripted side is named (`RcssEnvConfig.scripted`,
a tournament's `name:ext=/path/to/start.sh`, a fixed training opponent).
"""

from __future__ import annotations

import logging
import os
import shutil
import signal
import subprocess
import tempfile
import time
import weakref
from pathlib import Path

from rcss_bridge.server.guardian import guard, release
from rcss_bridge.server.process import RcssError, ServerPorts

logger = logging.getLogger(__name__)

EXTERNAL_PREFIX = "ext="
EXTERNAL_PREFIXES = (EXTERNAL_PREFIX, "ext:")  # `ext:` needs no quotes on Hydra's command line
FULL_TEAM = 11
OUTPUT_FILE = "team.out"
STOP_TIMEOUT_S = 3.0
POLL_S = 0.05


class RcssExternalTeamError(RcssError):
    """An external team that failed to play: a script that exited with an error or does not
    run, players that never connected. The message is one line and names the script."""


def external_script(scripted: str | None) -> str | None:
    """The script path of an `ext=PATH` (or `ext:PATH`) side, else None (`"naive"`, None).

    >>> external_script("ext=/opt/helios/start.sh"), external_script("naive")
    ('/opt/helios/start.sh', None)
    """
    for prefix in EXTERNAL_PREFIXES:
        if scripted is not None and scripted.startswith(prefix):
            return scripted[len(prefix) :]
    return None


def absolute(scripted: str) -> str:
    """An `ext=PATH` (or `ext:PATH`) side as `ext=` and PATH made absolute (processes started
    elsewhere find it); other names as they are."""
    script = external_script(scripted)
    if script is None or not script.strip():
        return scripted
    return EXTERNAL_PREFIX + os.path.abspath(os.path.expanduser(script))


def check_script(path: str | Path) -> Path:
    """The absolute path of an executable start script; a one-line `ValueError` otherwise."""
    script = Path(path).expanduser()
    if not str(path).strip():
        raise ValueError("external team: ext= names no start script")
    if not script.is_file():
        raise ValueError(f"external team: no start script at {str(path)!r}")
    if not os.access(script, os.X_OK):
        raise ValueError(f"external team: {str(path)!r} is not executable (chmod +x it)")
    return script.resolve()


def team_arguments(ports: ServerPorts, *, name: str, size: int) -> list[str]:
    """The start script's options for a team `name` of `size` players on `ports`.

    >>> team_arguments(ServerPorts(6000, 6001, 6002), name="away", size=2)
    ['-h', '127.0.0.1', '-p', '6000', '-P', '6002', '-t', 'away', '-n', '2']
    """
    args = ["-h", ports.host, "-p", str(ports.player), "-P", str(ports.coach), "-t", name]
    return args + (["-n", str(size)] if size < FULL_TEAM else [])


def _kill_group(
    pgid: int,
    process: subprocess.Popen[bytes],
    workdir: str,
    timeout_s: float,
    watcher: subprocess.Popen[bytes] | None = None,
) -> None:
    """SIGTERM every process of the group, SIGKILL what is left after `timeout_s`, reap the
    script and remove its folder (also run at garbage collection and exit)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(pgid, sig)
        except ProcessLookupError:
            break
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and _group_alive(pgid):
            process.poll()  # reap the script itself once it exits
            time.sleep(POLL_S)
        if not _group_alive(pgid):
            break
    try:
        process.wait(timeout_s)
    except subprocess.TimeoutExpired:
        logger.warning("external team: the start script (pid %d) did not exit", process.pid)
    shutil.rmtree(workdir, ignore_errors=True)
    release(watcher)


def _group_alive(pgid: int) -> bool:
    """Whether a process of group `pgid` still runs; zombies count as gone (in a container
    nobody may reap the players a script left behind)."""
    proc = Path("/proc")
    if not proc.is_dir():  # no procfs: ask the kernel (zombies count as alive there)
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return False
        return True
    for entry in proc.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            state, _, group = (entry / "stat").read_text().rsplit(")", 1)[1].split()[:3]
        except (OSError, ValueError):
            continue  # gone while we looked
        if int(group) == pgid and state != "Z":
            return True
    return False


class ExternalTeam:
    """One external team's start script, launched against one server at a time."""

    def __init__(self, script: str | Path, *, name: str, size: int) -> None:
        if not 1 <= size <= FULL_TEAM:
            raise ValueError(f"an external team has 1..{FULL_TEAM} players, got {size}")
        self.script = check_script(script)
        self.name = name
        self.size = size
        self._process: subprocess.Popen[bytes] | None = None
        self._workdir: str | None = None
        self._finalizer: weakref.finalize | None = None

    @property
    def pgid(self) -> int | None:
        """The process group of everything the script started (None when not launched)."""
        return None if self._process is None else self._process.pid

    def launch(self, ports: ServerPorts) -> None:
        """Run the start script against the server on `ports` (stopping an earlier launch)."""
        self.stop()
        workdir = tempfile.mkdtemp(prefix="rcss-team-")
        args = [str(self.script), *team_arguments(ports, name=self.name, size=self.size)]
        with open(os.path.join(workdir, OUTPUT_FILE), "wb") as output:
            try:
                process = subprocess.Popen(
                    args,
                    cwd=self.script.parent,
                    stdin=subprocess.DEVNULL,
                    stdout=output,
                    stderr=subprocess.STDOUT,
                    start_new_session=True,
                )
            except OSError as error:  # e.g. a bad interpreter line
                shutil.rmtree(workdir, ignore_errors=True)
                raise RcssExternalTeamError(
                    f"external team {self.name!r}: {self.script} does not run: {error}"
                ) from None
        self._process, self._workdir = process, workdir
        self._finalizer = weakref.finalize(
            self,
            _kill_group,
            process.pid,
            process,
            workdir,
            STOP_TIMEOUT_S,
            guard(workdir, pgid=process.pid),  # if this process is killed: the same
        )
        logger.info("external team %r: %s (process group %d)", self.name, self.script, process.pid)

    def check(self) -> None:
        """`RcssExternalTeamError` if the script exited with an error (exiting with 0 is how
        helios-base's start.sh leaves its players running)."""
        if self._process is None:
            raise RcssExternalTeamError(f"external team {self.name!r}: not launched")
        code = self._process.poll()
        if code:
            raise RcssExternalTeamError(
                f"external team {self.name!r}: {self.script} exited with code {code}"
                f"{self._last_line()}"
            )

    def running(self) -> bool:
        """Whether any process the script started still runs."""
        return self.pgid is not None and _group_alive(self.pgid)

    def output_tail(self, lines: int = 20) -> str:
        """The last `lines` lines the script and its players printed."""
        if self._workdir is None:
            return ""
        path = Path(self._workdir) / OUTPUT_FILE
        text = path.read_bytes().decode(errors="replace") if path.exists() else ""
        return "\n".join(text.splitlines()[-lines:])

    def never_connected(self, connected: int, waited_s: float) -> RcssExternalTeamError:
        """The error for players that did not all connect in time."""
        return RcssExternalTeamError(
            f"external team {self.name!r}: {connected} of {self.size} players connected in "
            f"{waited_s:.0f} s ({self.script}){self._last_line()}"
        )

    def stop(self) -> None:
        """Stop every process the script started and remove its files; safe to repeat."""
        if self._finalizer is not None:
            self._finalizer()
        self._process = self._workdir = self._finalizer = None

    def _last_line(self) -> str:
        lines = [line for line in self.output_tail().splitlines() if line.strip()]
        return f"; its last output: {lines[-1].strip()}" if lines else ""
