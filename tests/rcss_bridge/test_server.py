"""RcssServer without rcssserver: option building, port picking, and the process life cycle
against a stand-in executable (a short Python script) that behaves like the real binary where
it matters: it binds the three ports, answers the readiness probe on the player port, exits on
SIGTERM, and can fail like rcssserver does ("Address already in use", a bad option)."""

from __future__ import annotations

import json
import os
import signal
import socket
import stat
import sys
import textwrap
import time
from pathlib import Path

import pytest
from orphans import what_a_killed_owner_leaves

from rcss_bridge.server.process import (
    MISSED_CYCLE,
    PORT_CLASH,
    RcssBinaryNotFound,
    RcssError,
    RcssServer,
    RcssServerDied,
    RcssStartError,
    ServerConfig,
    ServerPorts,
    find_binary,
    format_option,
    free_udp_ports,
    orphan_guard,
    server_arguments,
    server_version,
)

# FAKE_MODE: "ok", "clash" (the first FAKE_CLASHES starts), "fail" (a bad option), "silent"
# (never answers), "missed" (prints two missed-cycle lines). Each start appends its argv, cwd
# and RCSS_CONF_DIR to FAKE_RECORD as one JSON line.
FAKE_SERVER = textwrap.dedent(
    f"""\
    #!{sys.executable}
    import json, os, signal, socket, sys
    options = dict(arg.split("=", 1) for arg in sys.argv[1:])
    mode = os.environ.get("FAKE_MODE", "ok")
    record = os.environ["FAKE_RECORD"]
    with open(record, "a") as out:
        out.write(json.dumps({{"argv": sys.argv[1:], "cwd": os.getcwd(),
                              "conf": os.environ.get("RCSS_CONF_DIR")}}) + "\\n")
    starts = sum(1 for _ in open(record))
    print("rcssserver-19.0.0 (stand-in)", flush=True)
    if mode == "clash" and starts <= int(os.environ.get("FAKE_CLASHES", "1")):
        print("Error initializing sockets: port=1. {PORT_CLASH}", file=sys.stderr)
        sys.exit(1)
    if mode == "fail":
        print("bogus option", file=sys.stderr)
        sys.exit(2)
    sockets = []
    for name in ("server::port", "server::coach_port", "server::olcoach_port"):
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("", int(options[name])))
        sockets.append(sock)
    if mode == "missed":
        print("{MISSED_CYCLE} at 5\\n{MISSED_CYCLE} at 6", file=sys.stderr, flush=True)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    while True:
        data, sender = sockets[0].recvfrom(4096)
        if mode != "silent":
            sockets[0].sendto(b"(error unknown_command)\\x00", sender)
    """
)


@pytest.fixture
def fake_binary(tmp_path, monkeypatch):
    path = tmp_path / "rcssserver"
    path.write_text(FAKE_SERVER)
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setenv("FAKE_RECORD", str(tmp_path / "starts.jsonl"))
    monkeypatch.setenv("FAKE_MODE", "ok")
    return path


def starts(tmp_path: Path) -> list[dict]:
    record = tmp_path / "starts.jsonl"
    if not record.exists():
        return []
    return [json.loads(line) for line in record.read_text().splitlines()]


def test_missing_binary_says_how_to_get_one(tmp_path):
    missing = str(tmp_path / "no-such-rcssserver")
    with pytest.raises(RcssBinaryNotFound) as error:
        RcssServer(ServerConfig(binary=missing))
    assert isinstance(error.value, RcssError)
    text = str(error.value)
    assert missing in text
    assert "19.0.0" in text
    assert "github.com/rcsoccersim/rcssserver" in text
    assert "CMake" in text
    assert "PATH" in text
    assert "ServerConfig.binary" in text


def test_find_binary_on_path(fake_binary, monkeypatch):
    monkeypatch.setenv("PATH", str(fake_binary.parent), prepend=os.pathsep)
    assert find_binary() == str(fake_binary)
    assert find_binary(str(fake_binary)) == str(fake_binary)


def test_default_arguments():
    args = server_arguments(ServerConfig(), ServerPorts(7000, 7001, 7002), "/tmp/run")
    options = dict(arg.split("=", 1) for arg in args)
    assert options == {
        "server::port": "7000",
        "server::coach_port": "7001",
        "server::olcoach_port": "7002",
        "server::synch_mode": "true",
        "server::auto_mode": "false",
        "server::coach_w_referee": "true",
        "server::game_logging": "false",
        "server::text_logging": "false",
        "server::keepaway_logging": "false",
        "server::game_log_dir": "/tmp/run",
        "server::text_log_dir": "/tmp/run",
        "server::keepaway_log_dir": "/tmp/run",
        "server::half_time": "-1",
        "server::synch_micro_sleep": "1000",
        "player::allow_mult_default_type": "true",
    }


def test_optional_and_extra_arguments():
    config = ServerConfig(
        half_time=300,
        homogeneous=False,
        drop_ball_time=1,
        ball_stuck_area=0.0,
        options={"server::fullstate_l": True, "server::synch_mode": False},
    )
    args = server_arguments(config, ServerPorts(1, 2, 3), "/x")
    options = dict(arg.split("=", 1) for arg in args)
    assert options["server::half_time"] == "300"
    assert "player::allow_mult_default_type" not in options
    assert options["server::drop_ball_time"] == "1"
    assert options["server::ball_stuck_area"] == "0.0"
    assert options["server::fullstate_l"] == "true"
    assert options["server::synch_mode"] == "false"  # extra options override the defaults


@pytest.mark.parametrize("name", ["server::port", "server::game_log_dir"])
def test_managed_options_are_refused(name):
    with pytest.raises(ValueError, match="set by RcssServer"):
        server_arguments(ServerConfig(options={name: 1}), ServerPorts(1, 2, 3), "/x")


def test_options_need_a_namespace():
    with pytest.raises(ValueError, match="namespace"):
        server_arguments(ServerConfig(options={"half_time": 1}), ServerPorts(1, 2, 3), "/x")


def test_format_option():
    assert [format_option(v) for v in (True, False, 3, 0.5, "a b")] == [
        "true",
        "false",
        "3",
        "0.5",
        "a b",
    ]


def test_free_udp_ports_are_distinct_and_free():
    ports = free_udp_ports(3)
    assert len(set(ports)) == 3
    for port in ports:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.bind(("", port))


def test_life_cycle(fake_binary, tmp_path):
    server = RcssServer(ServerConfig(binary=str(fake_binary)))
    with pytest.raises(RcssError, match="not running"):
        server.ensure_alive()
    with server:
        ports = server.ports
        assert server.is_alive()
        server.ensure_alive()
        (record,) = starts(tmp_path)
        workdir = Path(record["cwd"])
        # Everything the server writes stays in its own temp dir, not in our cwd.
        assert workdir != Path.cwd()
        assert workdir.name.startswith("rcssserver-")
        assert record["conf"] == str(workdir / "conf")
        options = dict(arg.split("=", 1) for arg in record["argv"])
        assert options["server::text_log_dir"] == str(workdir)
        assert int(options["server::port"]) == ports.player
        assert int(options["server::coach_port"]) == ports.trainer
        assert int(options["server::olcoach_port"]) == ports.coach
        assert "stand-in" in server.output_tail()
        pid = server.pid
        with pytest.raises(RcssError, match="already started"):
            server.start()
    assert not server.is_alive()
    assert not workdir.exists()
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # type: ignore[arg-type]
    server.stop()  # stopping twice is fine


def test_side_by_side(fake_binary):
    config = ServerConfig(binary=str(fake_binary))
    with RcssServer(config) as first, RcssServer(config) as second:
        assert first.is_alive()
        assert second.is_alive()
        assert first.pid != second.pid
        ports = {first.ports.player, first.ports.trainer, first.ports.coach}
        ports |= {second.ports.player, second.ports.trainer, second.ports.coach}
        assert len(ports) == 6


def wait_dead(server: RcssServer) -> None:
    for _ in range(500):
        if not server.is_alive():
            return
        time.sleep(0.01)
    raise AssertionError("the server did not exit")


def test_dead_server_is_reported_and_restart_works(fake_binary):
    with RcssServer(ServerConfig(binary=str(fake_binary))) as server:
        old_pid = server.pid
        assert old_pid is not None
        os.kill(old_pid, signal.SIGKILL)
        wait_dead(server)
        with pytest.raises(RcssServerDied) as error:
            server.ensure_alive()
        assert error.value.returncode == -signal.SIGKILL
        assert "stand-in" in error.value.output
        assert "restart()" in str(error.value)
        server.restart()
        assert server.is_alive()
        assert server.pid != old_pid


@pytest.mark.skipif(orphan_guard() == (), reason="util-linux's setpriv is not installed")
def test_a_killed_owner_takes_its_server_with_it(fake_binary):
    """A process that started a server and is killed with SIGKILL (no cleanup runs) leaves
    no server behind (the kernel sends the server SIGTERM, `orphan_guard`) and no folder."""
    left = what_a_killed_owner_leaves(str(fake_binary))
    assert not left.running
    assert not left.folder  # its folder is removed by its watcher (`guardian`)


def test_port_clash_is_retried(fake_binary, tmp_path, monkeypatch):
    monkeypatch.setenv("FAKE_MODE", "clash")
    monkeypatch.setenv("FAKE_CLASHES", "2")
    with RcssServer(ServerConfig(binary=str(fake_binary), port_attempts=3)) as server:
        assert server.is_alive()
    assert len(starts(tmp_path)) == 3
    ports = [dict(a.split("=", 1) for a in s["argv"])["server::port"] for s in starts(tmp_path)]
    assert len(set(ports)) == 3  # fresh ports each time
    assert all(not Path(s["cwd"]).exists() for s in starts(tmp_path))


def test_port_clash_every_time(fake_binary, monkeypatch):
    monkeypatch.setenv("FAKE_MODE", "clash")
    monkeypatch.setenv("FAKE_CLASHES", "9")
    with pytest.raises(RcssStartError, match="after 2 attempts"):
        RcssServer(ServerConfig(binary=str(fake_binary), port_attempts=2)).start()


def test_failed_start_shows_the_output(fake_binary, tmp_path, monkeypatch):
    monkeypatch.setenv("FAKE_MODE", "fail")
    with pytest.raises(RcssStartError, match="code 2") as error:
        RcssServer(ServerConfig(binary=str(fake_binary))).start()
    assert "bogus option" in str(error.value)
    assert not Path(starts(tmp_path)[0]["cwd"]).exists()


def test_silent_server_times_out(fake_binary, tmp_path, monkeypatch):
    monkeypatch.setenv("FAKE_MODE", "silent")
    server = RcssServer(ServerConfig(binary=str(fake_binary), start_timeout_s=0.5))
    with pytest.raises(RcssStartError, match="did not answer"):
        server.start()
    assert not server.is_alive()
    assert not Path(starts(tmp_path)[0]["cwd"]).exists()


def test_missed_cycles_are_counted(fake_binary, monkeypatch):
    monkeypatch.setenv("FAKE_MODE", "missed")
    with RcssServer(ServerConfig(binary=str(fake_binary))) as server:
        for _ in range(500):  # the lines may land a moment after the probe is answered
            if server.missed_cycles() == 2:
                break
            time.sleep(0.01)
        assert server.missed_cycles() == 2
        assert server.missed_cycles() == 2  # each line is counted once


def shell_binary(tmp_path: Path, body: str) -> str:
    path = tmp_path / "rcssserver"
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return str(path)


def test_server_version_and_why_a_binary_does_not_run(tmp_path):
    # rcssserver 19 prints its version and a copyright notice, and exits with 1
    binary = shell_binary(tmp_path, 'echo "rcssserver-19.0.0"\necho\necho "Copyright"\nexit 1\n')
    assert server_version(binary) == "rcssserver-19.0.0"
    # what the dynamic loader prints when the install prefix's lib/ is not on LD_LIBRARY_PATH
    binary = shell_binary(
        tmp_path,
        'echo "$0: error while loading shared libraries: librcssclangparser.so.18: cannot '
        'open shared object file: No such file or directory" >&2\nexit 127\n',
    )
    with pytest.raises(RcssStartError) as caught:
        server_version(binary)
    message = str(caught.value)
    assert "cannot load its shared library librcssclangparser.so.18" in message
    assert "LD_LIBRARY_PATH" in message
    assert "\n" not in message
    binary = shell_binary(tmp_path, 'echo "unknown option --version" >&2\nexit 2\n')
    with pytest.raises(RcssStartError, match="exited with code 2: unknown option --version"):
        server_version(binary)


def test_the_version_probe_leaves_the_callers_folder_alone(tmp_path, monkeypatch):
    # rcssserver writes ./~/.rcssserver/*.conf even for --version unless RCSS_CONF_DIR is set
    caller = tmp_path / "caller"
    caller.mkdir()
    monkeypatch.chdir(caller)
    binary = shell_binary(
        tmp_path,
        'test -n "$RCSS_CONF_DIR" || exit 3\nmkdir -p "./~/.rcssserver"\n'
        'echo "rcssserver-19.0.0"\n',
    )
    assert server_version(binary) == "rcssserver-19.0.0"
    assert list(caller.iterdir()) == []
