"""The server and client layers against a real rcssserver 19 (skipped when it is not on PATH).

Timeouts are generous and nothing is timed: the machine may be loaded.
"""

from __future__ import annotations

import math
import os
import shutil
import signal

import pytest
from orphans import what_a_killed_owner_leaves

from rcss_bridge.naive import NaivePlayer
from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import ChangePlayerType, Hear, SeeGlobal, SenseBody, latest
from rcss_bridge.server.clients import Cycle, SyncClients
from rcss_bridge.server.process import (
    RcssBinaryNotFound,
    RcssServer,
    RcssServerDied,
    orphan_guard,
)

needs_server = pytest.mark.skipif(
    shutil.which("rcssserver") is None, reason="rcssserver 19 is not on PATH"
)
TIMEOUT_S = 20.0


def times(cycle: Cycle) -> set[int]:
    """The server time every client saw in `cycle` (sense_body for players)."""
    seen = set()
    for messages in cycle.players:
        body = latest(messages, SenseBody)
        assert body is not None
        seen.add(body.time)
    view = latest(cycle.trainer, SeeGlobal)
    assert view is not None
    seen.add(view.time)
    return seen


def kick_off(clients: SyncClients) -> Cycle:
    idle = [""] * len(clients.players)
    clients.step(idle, trainer=[commands.start()], timeout_s=TIMEOUT_S)
    return clients.step(idle, trainer=[commands.change_mode("play_on")], timeout_s=TIMEOUT_S)


@needs_server
def test_22_players_and_trainer_step_in_sync():
    with (
        RcssServer() as server,
        SyncClients.connect(server.ports, liveness=server.ensure_alive) as clients,
    ):
        assert [(p.side, p.unum) for p in clients.players] == [
            (side, unum) for side in "lr" for unum in range(1, 12)
        ]
        assert [p.goalie for p in clients.players].count(True) == 2
        idle = [""] * 22
        # Before kick-off the server clock stands still, but every step is one cycle.
        before = [times(clients.step(idle, timeout_s=TIMEOUT_S)) for _ in range(3)]
        assert before == [{0}] * 3
        assert clients.cycles == 3
        cycle = kick_off(clients)
        (time,) = times(cycle)
        kinds = set()
        for step in range(1, 31):
            cycle = clients.step([commands.dash(60)] * 22, timeout_s=TIMEOUT_S)
            assert times(cycle) == {time + step}  # one cycle per step, for every client
            kinds |= {type(m) for messages in cycle.players for m in messages}
        assert ChangePlayerType not in kinds  # homogeneous: no hetero types at kick-off
        assert clients.cycles == 3 + 2 + 30
        assert all(p.malformed == 0 for p in clients.players)


@needs_server
def test_trainer_moves_and_modes():
    with (
        RcssServer() as server,
        SyncClients.connect(
            server.ports, team_sizes=(2, 1), liveness=server.ensure_alive
        ) as clients,
    ):
        kick_off(clients)
        cycle = clients.step(
            ["", "", ""],
            trainer=[
                commands.move_ball(10, 5),
                commands.move_player("home", 2, -10, 3, 90),
                commands.recover(),
            ],
            timeout_s=TIMEOUT_S,
        )
        view = latest(cycle.trainer, SeeGlobal)
        assert view is not None
        assert view.ball is not None
        assert (view.ball.x, view.ball.y) == (10, 5)
        (moved,) = [p for p in view.players if (p.team, p.unum) == ("home", 2)]
        assert (moved.x, moved.y, moved.body) == (-10, 3, 90)
        cycle = clients.step(
            ["", "", ""], trainer=[commands.change_mode("free_kick_l")], timeout_s=TIMEOUT_S
        )
        heard = [m for m in cycle.players[2] if isinstance(m, Hear) and m.sender == "referee"]
        assert [m.message for m in heard] == ["free_kick_l"]


@needs_server
def test_two_servers_side_by_side():
    with RcssServer() as first, RcssServer() as second:
        assert first.ports != second.ports
        with (
            SyncClients.connect(first.ports, team_sizes=(1, 1)) as a,
            SyncClients.connect(second.ports, team_sizes=(1, 1)) as b,
        ):
            kick_off(a)
            for _ in range(5):
                a.step(["", ""], timeout_s=TIMEOUT_S)  # only the first server's clock runs
            (time_a,) = times(a.step(["", ""], timeout_s=TIMEOUT_S))
            (time_b,) = times(b.step(["", ""], timeout_s=TIMEOUT_S))
            assert time_b == 0
            assert time_a > 5


def test_missing_binary_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(RcssBinaryNotFound, match=r"build release 19\.0\.0"):
        RcssServer()


@needs_server
def test_killed_server_is_reported_and_restarted():
    with RcssServer() as server:
        clients = SyncClients.connect(server.ports, team_sizes=(2, 2), liveness=server.ensure_alive)
        kick_off(clients)
        clients.step([""] * 4, timeout_s=TIMEOUT_S)
        assert server.pid is not None
        os.kill(server.pid, signal.SIGKILL)
        with pytest.raises(RcssServerDied) as error:
            clients.step([""] * 4, timeout_s=TIMEOUT_S)
        assert error.value.returncode == -signal.SIGKILL
        clients.close()
        ports = server.restart()
        with SyncClients.connect(ports, team_sizes=(2, 2), liveness=server.ensure_alive) as fresh:
            cycle = kick_off(fresh)
            assert times(fresh.step([""] * 4, timeout_s=TIMEOUT_S)) == {min(times(cycle)) + 1}


@needs_server
def test_naive_team_attacks_and_localises():
    # 3 naive players against an idle goalie: the ball goes towards the right goal, and the
    # poses fitted from the players' flags lie near the trainer's true positions.
    with (
        RcssServer() as server,
        SyncClients.connect(
            server.ports, team_sizes=(3, 1), liveness=server.ensure_alive
        ) as clients,
    ):
        bots = [NaivePlayer(side="l") for _ in range(3)]
        cycle = kick_off(clients)
        furthest = 0.0
        errors = []
        for _ in range(400):
            cycle = clients.step(
                [*(b.act(m) for b, m in zip(bots, cycle.players[:3], strict=True)), ""]
            )
            view = latest(cycle.trainer, SeeGlobal)
            assert view is not None
            assert view.ball is not None
            furthest = max(furthest, view.ball.x)
            for bot, player in zip(bots, clients.players[:3], strict=True):
                (true,) = [
                    p for p in view.players if (p.team, p.unum) == (player.team, player.unum)
                ]
                pose = bot.localiser.pose
                if pose is not None and pose.landmarks >= 2:
                    errors.append(math.hypot(pose.x - true.x, pose.y - true.y))
        assert furthest > 30.0
        assert len(errors) > 300
        assert sorted(errors)[len(errors) // 2] < 0.5  # median error of fitted poses


@needs_server
@pytest.mark.skipif(orphan_guard() == (), reason="util-linux's setpriv is not installed")
def test_a_killed_trainer_leaves_no_server_running():
    left = what_a_killed_owner_leaves(None)
    assert not left.running
    assert not left.folder
