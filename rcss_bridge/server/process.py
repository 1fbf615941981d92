"""Run rcssserver 19 as a subprocess: free loopback ports, synchronous mode, no log files.

    with RcssServer() as server:          # ServerConfig() defaults, rcssserver from PATH
        clients = SyncClients.connect(server.ports, liveness=server.ensure_alive)
        ...
        if not server.is_alive():
            server.restart()              # new ports: connect the clients again

Each server gets three free UDP ports (players, trainer, online coach), a private temporary
directory as its working directory, `RCSS_CONF_DIR` (where it writes server.conf, player.conf
and CSVSaver.conf instead of ~/.rcssserver) and log directories, and one file there for its
stdout and stderr; `stop()` removes it all. Many servers run side by side, one per rollout
worker. The options every server gets (`server_arguments`):

| option                                       | why                                         |
|----------------------------------------------|---------------------------------------------|
| `server::synch_mode=true`                    | a cycle ends when every client sent `(done)` |
| `server::auto_mode=false`                    | the trainer kicks off (`(start)`)           |
| `server::coach_w_referee=true`               | a trainer on the trainer port, referee on   |
| `server::{game,text,keepaway}_logging=false` | no logs; their dirs point to the temp dir   |
| `server::half_time=-1` (`half_time`)         | no half time: the trainer ends episodes     |
| `player::allow_mult_default_type=true`       | `homogeneous`: all players keep type 0      |
| `server::drop_ball_time`, `ball_stuck_area`  | only when set (1 and 0: drop balls at once) |
| `server::synch_micro_sleep=1000`             | `synch_micro_sleep_us`, see below           |

`homogeneous` stops the random heterogeneous types the server hands out at the first kick-off;
`drop_ball_time=1` with `ball_stuck_area=0` turns every set piece nobody takes into a drop ball
one cycle later (see tests/fixtures/rcss/README.md). While it waits for the clients' `(done)`
the server polls its sockets, sleeping `synch_micro_sleep` µs between polls; its default of 1
keeps a busy server on a CPU the clients need: 1000 µs costs at most 1 ms a cycle and gave
~30% more cycles/s with 22 players on a loaded 2-core machine.

The server binds its ports on every interface (rcssserver has no option for the address);
clients talk to it on `ServerConfig.host` (127.0.0.1). In synchronous mode the server waits at
most 1.25 s per cycle for the clients' `(done)` ("Someone missed a cycle", `missed_cycles()`)
and exits after 20 such cycles in a row once the clock runs; `ensure_alive()` turns an exit
into `RcssServerDied`, which a worker handles with `restart()`.

No server outlives the process that started it: where util-linux's `setpriv` is installed
(every Debian and Ubuntu), the server runs under `setpriv --pdeathsig TERM` (`orphan_guard`),
so the kernel sends it SIGTERM when the thread that started it ends, a trainer killed with
SIGKILL included. The runners start their servers on the main thread (Ray runs an actor's
methods and its tasks there too); a server started from a thread that ends before it would
be stopped with it. Its private folder goes too: a watcher (`guardian.guard`) removes it.
Without `setpriv` a trainer that is killed leaves its servers and their folders behind.
"""

from __future__ import annotations

import logging
import os
import selectors
import shutil
import socket
import subprocess
import tempfile
import time
import weakref
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeAlias

from rcss_bridge.server.guardian import guard, orphan_guard, release

logger = logging.getLogger(__name__)

BINARY_NAME = "rcssserver"
SERVER_VERSION = "19.0.0"
OUTPUT_FILE = "rcssserver.out"  # the server's stdout and stderr, inside its temp dir
PROBE = b"(ping)\x00"  # an unknown command: the player port answers (error unknown_command)
PROBE_INTERVAL_S = 0.1
PORT_CLASH = "Address already in use"
MISSED_CYCLE = "Someone missed a cycle"
MANAGED_OPTIONS = frozenset(
    f"server::{name}"
    for name in (
        "port",
        "coach_port",
        "olcoach_port",
        "game_log_dir",
        "text_log_dir",
        "keepaway_log_dir",
    )
)

OptionValue: TypeAlias = bool | int | float | str


class RcssError(RuntimeError):
    """Base of every rcss_bridge server and client error."""


class RcssBinaryNotFound(RcssError):
    """No rcssserver executable; the message says how to get one."""


class RcssStartError(RcssError):
    """The server did not come up (bad option, no free ports, too slow)."""


def summary(error: BaseException) -> str:
    """`error` in one line: its type and the first line of its message (a dead server's
    message goes on with the server's last output)."""
    first = str(error).strip().splitlines()[0] if str(error).strip() else ""
    return f"{type(error).__name__}: {first}" if first else type(error).__name__


class RcssServerDied(RcssError):
    """The server process exited; `returncode` and the last lines it wrote are kept."""

    def __init__(self, returncode: int | None, output: str) -> None:
        self.returncode = returncode
        self.output = output
        super().__init__(  # the first line is the summary (`summary`)
            f"rcssserver exited with code {returncode}\nrestart() starts a fresh one; its last "
            f"output:\n{output}"
        )


@dataclass(frozen=True)
class ServerPorts:
    """The UDP ports a server listens on; clients send their `(init ...)` there."""

    player: int
    trainer: int
    coach: int
    host: str = "127.0.0.1"


@dataclass(frozen=True)
class ServerConfig:
    """How to run rcssserver; `options` adds or overrides `namespace::name` options."""

    binary: str | None = None  # a path or a name on PATH; None: "rcssserver" on PATH
    host: str = "127.0.0.1"
    half_time: int = -1  # seconds of a half; negative: the game clock never stops the game
    homogeneous: bool = True
    drop_ball_time: int | None = None
    ball_stuck_area: float | None = None
    synch_micro_sleep_us: int = 1000
    options: Mapping[str, OptionValue] = field(default_factory=dict)
    start_timeout_s: float = 20.0
    stop_timeout_s: float = 5.0
    port_attempts: int = 5


def find_binary(binary: str | None = None) -> str:
    """The absolute path of the rcssserver executable; `RcssBinaryNotFound` if there is none."""
    wanted = binary or BINARY_NAME
    found = shutil.which(wanted)
    if found is None:
        where = f"at {wanted!r}" if binary else "on PATH"
        raise RcssBinaryNotFound(
            f"rcssserver not found {where}. The RoboCup bridge needs the RoboCup Soccer "
            f"Simulator server {SERVER_VERSION}: build release {SERVER_VERSION} from "
            "https://github.com/rcsoccersim/rcssserver with CMake, then put `rcssserver` "
            "on PATH or set ServerConfig.binary to its path."
        )
    return found


SHARED_LIBRARIES = "error while loading shared libraries"
PROBE_TIMEOUT_S = 10.0


def server_environment(workdir: str) -> dict[str, str]:
    """The environment of an rcssserver run in `workdir`: its config files go to
    `workdir/conf` (`RCSS_CONF_DIR`), not to ~/.rcssserver."""
    return dict(os.environ, RCSS_CONF_DIR=os.path.join(workdir, "conf"))


def server_version(binary: str) -> str:
    """`binary --version`'s version line (e.g. "rcssserver-19.0.0"); `RcssStartError` with one
    line saying why when it does not run, e.g. its shared libraries are not found. It runs in
    a private temporary folder, as a server does: rcssserver writes its config files even for
    `--version`."""
    with tempfile.TemporaryDirectory(prefix="rcssserver-") as workdir:
        env = server_environment(workdir)
        try:
            done = subprocess.run(
                [binary, "--version"],
                capture_output=True,
                timeout=PROBE_TIMEOUT_S,
                stdin=subprocess.DEVNULL,
                cwd=workdir,
                env=env,
                check=False,
            )
        except (OSError, subprocess.TimeoutExpired) as error:
            raise RcssStartError(f"{binary} does not run: {error}") from None
    output = (done.stdout + done.stderr).decode(errors="replace")
    lines = [line.strip() for line in output.splitlines() if line.strip()]
    if SHARED_LIBRARIES in output:
        missing = next(line for line in lines if SHARED_LIBRARIES in line)
        library = missing.split(SHARED_LIBRARIES, 1)[1].strip(" :").split(":")[0]
        raise RcssStartError(
            f"{binary} cannot load its shared library {library}: add the folder that holds "
            "it (the install prefix's lib/) to LD_LIBRARY_PATH"
        )
    version = next((line for line in lines if line.startswith(BINARY_NAME)), None)
    if version is not None:  # rcssserver 19 prints it and exits with 1
        return version
    if done.returncode != 0:
        first = lines[0] if lines else "no output"
        raise RcssStartError(f"{binary} --version exited with code {done.returncode}: {first}")
    return lines[0] if lines else ""


def format_option(value: OptionValue) -> str:
    """Option text as rcssserver reads it: `true`/`false` for booleans."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def server_arguments(config: ServerConfig, ports: ServerPorts, log_dir: str) -> list[str]:
    """The command-line options (without the binary) for one server.

    >>> server_arguments(ServerConfig(), ServerPorts(6000, 6001, 6002), "/tmp/x")[:2]
    ['server::port=6000', 'server::coach_port=6001']
    """
    clash = MANAGED_OPTIONS & config.options.keys()
    if clash:
        raise ValueError(f"options {sorted(clash)} are set by RcssServer itself")
    for name in config.options:
        if "::" not in name:
            raise ValueError(f"option {name!r} needs its namespace, e.g. 'server::{name}'")
    options: dict[str, OptionValue] = {
        "server::port": ports.player,
        "server::coach_port": ports.trainer,
        "server::olcoach_port": ports.coach,
        "server::synch_mode": True,
        "server::auto_mode": False,
        "server::coach_w_referee": True,
        "server::game_logging": False,
        "server::text_logging": False,
        "server::keepaway_logging": False,
        "server::game_log_dir": log_dir,
        "server::text_log_dir": log_dir,
        "server::keepaway_log_dir": log_dir,
        "server::half_time": config.half_time,
        "server::synch_micro_sleep": config.synch_micro_sleep_us,
    }
    if config.homogeneous:
        options["player::allow_mult_default_type"] = True
    if config.drop_ball_time is not None:
        options["server::drop_ball_time"] = config.drop_ball_time
    if config.ball_stuck_area is not None:
        options["server::ball_stuck_area"] = config.ball_stuck_area
    options.update(config.options)
    return [f"{name}={format_option(value)}" for name, value in options.items()]


def free_udp_ports(count: int) -> tuple[int, ...]:
    """`count` distinct UDP ports that are free on every interface right now."""
    sockets = []
    try:
        for _ in range(count):
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sockets.append(sock)
            sock.bind(("", 0))
        return tuple(sock.getsockname()[1] for sock in sockets)
    finally:
        for sock in sockets:
            sock.close()


def _shutdown(
    process: subprocess.Popen[bytes],
    workdir: str,
    timeout_s: float,
    watcher: subprocess.Popen[bytes] | None,
) -> None:
    """Stop a server process, remove its directory and end its watcher (also run at
    garbage collection)."""
    if process.poll() is None:
        process.terminate()  # rcssserver catches SIGTERM and exits cleanly
        try:
            process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    shutil.rmtree(workdir, ignore_errors=True)
    release(watcher)


class RcssServer:
    """One rcssserver process; `start()` / `stop()` or use it as a context manager."""

    def __init__(self, config: ServerConfig | None = None) -> None:
        self.config = config or ServerConfig()
        self._binary = find_binary(self.config.binary)
        self._process: subprocess.Popen[bytes] | None = None
        self._ports: ServerPorts | None = None
        self._workdir: str | None = None
        self._finalizer: weakref.finalize | None = None
        self._output_read = 0
        self._missed = 0

    def __enter__(self) -> RcssServer:
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()

    @property
    def ports(self) -> ServerPorts:
        if self._ports is None:
            raise RcssError("the server is not running; call start() first")
        return self._ports

    @property
    def pid(self) -> int | None:
        return None if self._process is None else self._process.pid

    def start(self) -> ServerPorts:
        """Launch the server on fresh free ports and wait until it answers; its ports."""
        if self._process is not None:
            raise RcssError("the server is already started; stop() or restart() it")
        attempts = max(1, self.config.port_attempts)
        for attempt in range(1, attempts + 1):
            player, trainer, coach = free_udp_ports(3)
            ports = ServerPorts(player, trainer, coach, host=self.config.host)
            self._launch(ports)
            try:
                ready = self._wait_ready()
            except BaseException:
                self.stop()
                raise
            if ready:
                logger.info("rcssserver pid %d on %s", self.pid, ports)
                return ports
            logger.info("rcssserver port clash on %s (attempt %d/%d)", ports, attempt, attempts)
            self.stop()
        raise RcssStartError(f"no free ports for rcssserver after {attempts} attempts")

    def stop(self) -> None:
        """Stop the server (SIGTERM, then SIGKILL) and remove its files; safe to repeat."""
        if self._finalizer is not None:
            self._finalizer()
        self._process = self._ports = self._workdir = self._finalizer = None

    def restart(self) -> ServerPorts:
        """A fresh server (e.g. after `RcssServerDied`); clients must connect to the new ports."""
        self.stop()
        return self.start()

    def is_alive(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def ensure_alive(self) -> None:
        """Raise `RcssServerDied` if the server process has exited."""
        if self._process is None:
            raise RcssError("the server is not running; call start() first")
        returncode = self._process.poll()
        if returncode is not None:
            raise RcssServerDied(returncode, self.output_tail())

    def output_tail(self, lines: int = 20) -> str:
        """The last `lines` lines the server printed (stdout and stderr)."""
        return "\n".join(self._read_output().splitlines()[-lines:])

    def missed_cycles(self) -> int:
        """How many cycles the server has run without some client's `(done)` so far."""
        path = self._output_path()
        if path is not None and path.exists():
            with path.open("rb") as output:
                output.seek(self._output_read)
                text = output.read()
            complete = text.rfind(b"\n") + 1  # whole lines only
            self._output_read += complete
            self._missed += text[:complete].count(MISSED_CYCLE.encode())
        return self._missed

    def _output_path(self) -> Path | None:
        return None if self._workdir is None else Path(self._workdir) / OUTPUT_FILE

    def _read_output(self) -> str:
        path = self._output_path()
        if path is None or not path.exists():
            return ""
        return path.read_bytes().decode(errors="replace")

    def _launch(self, ports: ServerPorts) -> None:
        workdir = tempfile.mkdtemp(prefix="rcssserver-")
        env = server_environment(workdir)
        args = [*orphan_guard(), self._binary, *server_arguments(self.config, ports, workdir)]
        with open(os.path.join(workdir, OUTPUT_FILE), "wb") as output:
            process = subprocess.Popen(
                args,
                cwd=workdir,
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=output,
                stderr=subprocess.STDOUT,
            )
        self._process, self._ports, self._workdir = process, ports, workdir
        self._output_read = self._missed = 0
        watcher = guard(workdir)  # removes the folder if this process is killed
        self._finalizer = weakref.finalize(
            self, _shutdown, process, workdir, self.config.stop_timeout_s, watcher
        )

    def _wait_ready(self) -> bool:
        """True once the player port answers a probe; False on a port clash.

        Raises `RcssStartError` if the server exits for another reason or is too slow.
        """
        assert self._process is not None
        assert self._ports is not None
        deadline = time.monotonic() + self.config.start_timeout_s
        target = (self.config.host, self._ports.player)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            probe.bind((self.config.host, 0))
            probe.setblocking(False)
            with selectors.DefaultSelector() as selector:
                selector.register(probe, selectors.EVENT_READ)
                while time.monotonic() < deadline:
                    if self._process.poll() is not None:
                        output = self.output_tail()
                        if PORT_CLASH in output:
                            return False
                        raise RcssStartError(
                            f"rcssserver exited with code {self._process.returncode} at start:"
                            f"\n{output}"
                        )
                    probe.sendto(PROBE, target)
                    if selector.select(PROBE_INTERVAL_S):
                        try:
                            _, sender = probe.recvfrom(4096)
                        except ConnectionRefusedError:  # ICMP: nobody on the port yet
                            continue
                        if sender[1] == self._ports.player and self._process.poll() is None:
                            return True
        raise RcssStartError(
            f"rcssserver did not answer on {target} within {self.config.start_timeout_s} s"
        )
