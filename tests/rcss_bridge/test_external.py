"""External RoboCup teams (`rcss_bridge.server.external`) without a server: the start script's
options, its processes started and every one of them stopped, and one-line errors for a
missing, unrunnable or failing script. Live games against one: test_external_live.py."""

from __future__ import annotations

import os
import stat
import time
from pathlib import Path

import pytest
from orphans import running, what_a_killed_team_owner_leaves

from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.server import external
from rcss_bridge.server.external import (
    ExternalTeam,
    RcssExternalTeamError,
    absolute,
    check_script,
    external_script,
    team_arguments,
)
from rcss_bridge.server.guardian import orphan_guard
from rcss_bridge.server.process import ServerPorts

PORTS = ServerPorts(6100, 6101, 6102)
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rcss_naive_team" / "start.sh"


def script(tmp_path: Path, body: str, name: str = "start.sh") -> Path:
    path = tmp_path / name
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return path


def wait_for(condition, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def test_helios_options_and_the_team_size():
    # helios-base's start.sh: -h host -p player port -P online coach port -t name [-n N]
    assert team_arguments(PORTS, name="away", size=11) == [
        "-h", "127.0.0.1", "-p", "6100", "-P", "6102", "-t", "away",
    ]  # fmt: skip
    assert team_arguments(PORTS, name="home", size=3)[-2:] == ["-n", "3"]


def test_ext_names_and_paths(tmp_path, monkeypatch):
    assert external_script("ext=/opt/h/start.sh") == "/opt/h/start.sh"
    assert external_script("naive") is None
    assert external_script(None) is None
    monkeypatch.chdir(tmp_path)
    assert absolute("ext=team/start.sh") == f"ext={tmp_path}/team/start.sh"
    assert absolute("rcss_naive") == "rcss_naive"


def test_bad_scripts_are_one_line_errors(tmp_path):
    not_executable = tmp_path / "plain.sh"
    not_executable.write_text("#!/bin/sh\n")
    for path, words in [
        (tmp_path / "missing.sh", "no start script at"),
        (not_executable, "not executable"),
        (tmp_path, "no start script at"),  # a folder
        ("", "names no start script"),
    ]:
        with pytest.raises(ValueError, match=words) as caught:
            check_script(path)
        assert "\n" not in str(caught.value)
    with pytest.raises(ValueError, match="no start script"):
        RcssEnvConfig(scripted=(None, f"ext={tmp_path}/missing.sh"))
    with pytest.raises(ValueError, match="at most one side"):
        RcssEnvConfig(scripted=(f"ext={EXAMPLE}", f"ext={EXAMPLE}"))
    with pytest.raises(ValueError, match=r"1\.\.11 players"):
        ExternalTeam(EXAMPLE, name="away", size=12)


def test_the_script_runs_in_its_folder_with_the_options(tmp_path):
    out = tmp_path / "args.txt"
    team = ExternalTeam(script(tmp_path, f'pwd > {out}\necho "$@" >> {out}\n'), name="b", size=2)
    team.launch(PORTS)
    try:
        wait_for(lambda: out.exists() and len(out.read_text().splitlines()) == 2)
        folder, args = out.read_text().splitlines()
        assert folder == str(tmp_path)
        assert args == "-h 127.0.0.1 -p 6100 -P 6102 -t b -n 2"
    finally:
        team.stop()


def test_stop_ends_every_process_the_script_left_running(tmp_path):
    # as helios-base's start.sh: players in the background, the script itself returns at once
    pids = tmp_path / "pids"
    body = "".join(f"sleep 300 &\necho $! >> {pids}\n" for _ in range(3))
    team = ExternalTeam(script(tmp_path, body), name="away", size=3)
    team.launch(PORTS)
    wait_for(lambda: pids.exists() and len(pids.read_text().split()) == 3)
    players = [int(pid) for pid in pids.read_text().split()]
    assert all(running(pid) for pid in players)
    assert team.running()
    team.check()  # the script exited with 0: that is how such a script works
    team.stop()
    assert not any(running(pid) for pid in players)
    assert not team.running()
    assert team.pgid is None
    team.stop()  # safe to repeat


def test_a_script_that_ignores_sigterm_is_killed(tmp_path, monkeypatch):
    monkeypatch.setattr(external, "STOP_TIMEOUT_S", 0.3)
    ready = tmp_path / "ready"
    team = ExternalTeam(
        script(tmp_path, f"trap '' TERM\ntouch {ready}\nwhile true; do sleep 0.1; done\n"),
        name="away",
        size=1,
    )
    team.launch(PORTS)
    wait_for(ready.exists)
    pgid = team.pgid
    assert pgid is not None
    team.stop()
    assert not external._group_alive(pgid)


def test_a_failing_script_says_why_in_one_line(tmp_path):
    team = ExternalTeam(
        script(tmp_path, 'echo "loading formations"\necho "no formation: 4-4-2"\nexit 3\n'),
        name="away",
        size=11,
    )
    team.launch(PORTS)
    try:
        wait_for(lambda: team._process is not None and team._process.poll() is not None)
        with pytest.raises(RcssExternalTeamError) as caught:
            team.check()
        message = str(caught.value)
        assert "exited with code 3" in message
        assert "no formation: 4-4-2" in message
        assert "\n" not in message
        late = team.never_connected(4, 20.0)
        assert "4 of 11 players connected in 20 s" in str(late)
        assert "no formation: 4-4-2" in str(late)
    finally:
        team.stop()


def test_a_script_that_cannot_run(tmp_path):
    team = ExternalTeam(script(tmp_path, "", name="start.sh"), name="away", size=1)
    team.script.write_text("#!/no/such/interpreter\n")
    with pytest.raises(RcssExternalTeamError, match="does not run"):
        team.launch(PORTS)


def test_the_example_team_is_an_executable_script():
    assert os.access(EXAMPLE, os.X_OK)
    assert check_script(EXAMPLE) == EXAMPLE


@pytest.mark.skipif(orphan_guard() == (), reason="util-linux's setpriv is not installed")
def test_a_killed_owner_takes_its_teams_players_and_folder_with_it(tmp_path):
    """A trainer SIGKILLed while an external team plays: the players its script left
    running (in a session of their own) are stopped and its folder removed all the same."""
    start = script(tmp_path, "sleep 300 &\nsleep 300 &\n")
    left = what_a_killed_team_owner_leaves(str(start))
    assert not left.running
    assert not left.folder
