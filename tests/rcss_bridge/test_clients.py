"""SyncClients against a fake rcssserver on loopback that replays the recorded transcripts.

The fake behaves like the real server where the clients depend on it: an init port for players
and one for the trainer, a dedicated socket per accepted client that sends the replies, and
lockstep cycles (each cycle: the transcript's next messages and a `(think)` to every stepped
client, then wait for all their `(done)`s, or move on after `missed_after_s`).
"""

from __future__ import annotations

import logging
import re
import selectors
import socket
import threading
import time
from dataclasses import dataclass, field

import pytest

from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import (
    CoachInit,
    Hear,
    InitReply,
    Ok,
    PlayerType,
    See,
    SeeGlobal,
    SenseBody,
    ServerParam,
    latest,
)
from rcss_bridge.protocol.parse import parse_message
from rcss_bridge.server import endpoint
from rcss_bridge.server.clients import (
    RcssDisconnected,
    RcssInitError,
    RcssMissedCycle,
    RcssTimeout,
    SyncClients,
)
from rcss_bridge.server.process import RcssError, RcssServerDied, ServerPorts

HOST = "127.0.0.1"
THINK = "(think)"
_INIT = re.compile(r"\(init (\w+) \(version 19\)( \(goalie\))?\)")


def split_cycles(lines: list[str]) -> list[list[str]]:
    """Received transcript lines cut at each (think), the think dropped."""
    cycles, current = [], []
    for line in lines:
        if line == THINK:
            cycles.append(current)
            current = []
        else:
            current.append(line)
    return cycles


@dataclass
class FakeClient:
    sock: socket.socket
    name: str
    address: tuple[str, int]
    cycles: list[list[str]]
    received: list[str] = field(default_factory=list)
    stepped: bool = False
    cycle: int = 0

    def next_cycle(self) -> list[str]:
        lines = self.cycles[min(self.cycle, len(self.cycles) - 1)]
        self.cycle += 1
        return lines


class FakeRcss:
    """A loopback stand-in for rcssserver 19 in synch mode, run in a thread."""

    def __init__(self, transcripts, *, missed_after_s: float = 30.0, refuse: str = "") -> None:
        player = transcripts.received("player_handshake.txt")
        first_cycle = next(i for i, line in enumerate(player) if line.startswith("(sense_body"))
        self.player_handshake = player[1:first_cycle]  # params and (ok synch_see)
        self.player_cycles = split_cycles(
            player[first_cycle:] + transcripts.received("player_cycles.txt")
        )
        trainer = transcripts.received("trainer_session.txt")
        self.trainer_handshake = [line for line in trainer[:25] if line.startswith("(")][1:4]
        self.trainer_cycles = [c for c in split_cycles(trainer) if c[-1].startswith("(see_glo")]
        self.missed_after_s = missed_after_s
        self.refuse = refuse  # a team name whose inits are refused with (error no_more_team)
        self.first_side = "l"
        self.frozen = threading.Event()  # no more cycles (a hung server)
        self.extra: list[str | bytes] = []  # lines added to the next cycle of every player
        self.to_close: list[str] = []  # clients whose socket the fake closes
        self.main_received: list[str] = []
        self.clients: list[FakeClient] = []
        self.teams: list[str] = []
        self.player_sock = self._socket()
        self.trainer_sock = self._socket()
        self.ports = ServerPorts(
            self.player_sock.getsockname()[1], self.trainer_sock.getsockname()[1], 1
        )
        self._selector = selectors.DefaultSelector()
        self._selector.register(self.player_sock, selectors.EVENT_READ, None)
        self._selector.register(self.trainer_sock, selectors.EVENT_READ, None)
        self._pending: set[int] = set()
        self._cycle_start = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        for key in list(self._selector.get_map().values()):
            key.fileobj.close()  # type: ignore[union-attr]
        self._selector.close()

    def client(self, name: str) -> FakeClient:
        return next(c for c in self.clients if c.name == name)

    @staticmethod
    def _socket() -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind((HOST, 0))
        return sock

    def _send(self, client: FakeClient, lines: list[str | bytes]) -> None:
        for line in lines:
            data = line if isinstance(line, bytes) else line.encode() + b"\x00"
            client.sock.sendto(data, client.address)

    def _run(self) -> None:
        while not self._stop.is_set():
            while self.to_close:
                client = self.client(self.to_close.pop())
                self._selector.unregister(client.sock)
                client.sock.close()
                client.stepped = False
            for key, _ in self._selector.select(0.005):
                sock = key.fileobj
                try:
                    data, address = sock.recvfrom(65536)  # type: ignore[union-attr]
                except OSError:
                    continue
                text = data.rstrip(b"\x00").decode()
                if key.data is None:
                    self.main_received.append(text)
                    self._init(sock, text, address)
                else:
                    self._command(key.data, text)
            self._cycle()

    def _init(self, main: socket.socket, text: str, address) -> None:
        if main is self.trainer_sock:
            client = self._accept("trainer", address, self.trainer_cycles)
            self._send(client, ["(init ok)", *self.trainer_handshake])
            return
        match = _INIT.fullmatch(text)
        if match is None or match.group(1) == self.refuse:
            main.sendto(b"(error no_more_team)\x00", address)
            return
        team = match.group(1)
        if team not in self.teams:
            self.teams.append(team)
        other = "r" if self.first_side == "l" else "l"
        side = self.first_side if team == self.teams[0] else other
        unum = 1 + sum(1 for c in self.clients if c.name.startswith(team + " "))
        client = self._accept(f"{team} {unum}", address, self.player_cycles)
        client.stepped = True
        self._send(client, [f"(init {side} {unum} before_kick_off)", *self.player_handshake])

    def _accept(self, name: str, address, cycles: list[list[str]]) -> FakeClient:
        client = FakeClient(self._socket(), name, address, cycles)
        self.clients.append(client)
        self._selector.register(client.sock, selectors.EVENT_READ, client)
        return client

    def _command(self, client: FakeClient, text: str) -> None:
        client.received.append(text)
        if text == "(eye on)":
            client.stepped = True
        if text.endswith("(done)"):
            self._pending.discard(id(client))

    def _cycle(self) -> None:
        """Start the next cycle once every stepped client is done (or too late)."""
        stepped = [c for c in self.clients if c.stepped]
        late = time.monotonic() - self._cycle_start > self.missed_after_s
        if self.frozen.is_set() or not stepped or (self._pending and not late):
            return
        extra, self.extra = self.extra, []
        for client in stepped:
            lines: list[str | bytes] = [*client.next_cycle()]
            if client.name != "trainer":
                lines += extra
            self._send(client, [*lines, THINK])
        self._pending = {id(c) for c in stepped}
        self._cycle_start = time.monotonic()


@pytest.fixture
def fake(transcripts):
    server = FakeRcss(transcripts)
    yield server
    server.close()


def connect(fake: FakeRcss, sizes=(2, 2), **kwargs) -> SyncClients:
    return SyncClients.connect(fake.ports, team_sizes=sizes, timeout_s=10.0, **kwargs)


def test_connect_handshake_and_reply_ports(fake):
    with connect(fake) as clients:
        players = clients.players
        assert [p.name for p in players] == ["home 1", "home 2", "away 1", "away 2"]
        assert [(p.side, p.unum, p.goalie) for p in players] == [
            ("l", 1, True),
            ("l", 2, False),
            ("r", 1, True),
            ("r", 2, False),
        ]
        # Only the inits went to the init ports, in order: trainer, the first player alone.
        assert fake.main_received == [
            "(init (version 19))",
            "(init home (version 19) (goalie))",
            "(init home (version 19))",
            "(init away (version 19) (goalie))",
            "(init away (version 19))",
        ]
        # Every client now talks to its own dedicated port.
        for player in players:
            assert player.attached
            assert player.port == fake.client(player.name).sock.getsockname()[1]
            assert player.port not in (fake.ports.player, fake.ports.trainer)
            # (server_param (ball_decay 0.94) ...) and 18 player types from the handshake
            assert player.server_param is not None
            assert player.server_param.params["ball_decay"] == 0.94
            assert sorted(player.player_types) == list(range(18))
            assert isinstance(player.init_reply, InitReply)
        assert clients.trainer is not None
        assert isinstance(clients.trainer.init_reply, CoachInit)
        assert fake.client("trainer").received[:2] == ["(eye on)", "(ear on)"]
        cycle = clients.current()
        assert cycle.index == 0
        assert all(latest(messages, SenseBody) is not None for messages in cycle.players)
        assert isinstance(latest(cycle.trainer, SeeGlobal), SeeGlobal)


def test_step_sends_commands_and_waits_for_the_next_cycle(fake):
    with connect(fake, sizes=(1, 1)) as clients:
        home, away = (fake.client(name) for name in ("home 1", "away 1"))
        before = (len(home.received), len(away.received))
        before_trainer = len(fake.client("trainer").received)
        cycle = clients.step(
            [commands.dash(50), commands.turn(30) + commands.turn_neck(10)],
            trainer=[commands.start(), commands.move_ball(0, 0)],
        )
        assert cycle.index == 1
        assert home.received[before[0] :] == ["(dash 50)(done)"]
        assert away.received[before[1] :] == ["(turn 30)(turn_neck 10)(done)"]
        # The trainer's commands go one per datagram (the server reads one), then (done).
        assert fake.client("trainer").received[before_trainer:] == [
            "(start)",
            "(move (ball) 0 0)",
            "(done)",
        ]
        # Each player got the transcript's next cycle, parsed, e.g. sense_body then see.
        sent = fake.player_cycles[home.cycle - 1]
        assert list(cycle.players[0]) == [parse_message(line) for line in sent]
        coach = fake.client("trainer")
        sent = fake.trainer_cycles[min(coach.cycle, len(fake.trainer_cycles)) - 1]
        assert list(cycle.trainer) == [parse_message(line) for line in sent]
        for step in range(2, 6):
            assert clients.step(["", ""]).index == step  # (think)s are counted, not time
        assert clients.cycles == 5


def test_two_servers_run_their_cycles_between_send_and_receive(transcripts):
    """`send` returns once the commands are out: both servers have their commands (and
    run their cycles) before the caller waits for either."""
    fakes = [FakeRcss(transcripts), FakeRcss(transcripts)]
    try:
        clients = [connect(fake, sizes=(1, 1)) for fake in fakes]
        for c in clients:
            c.send([commands.dash(50), commands.dash(60)])
        for fake in fakes:  # both servers got their commands before anyone waited
            deadline = time.monotonic() + 5.0
            # Each player has its own socket on the fake, read in no fixed order.
            while [fake.client(name).received[-1:] for name in ("home 1", "away 1")] != [
                ["(dash 50)(done)"],
                ["(dash 60)(done)"],
            ]:
                assert time.monotonic() < deadline
                time.sleep(0.01)
        assert [c.receive().index for c in clients] == [1, 1]
        assert [c.step(["", ""]).index for c in clients] == [2, 2]  # step still both halves
        for c in clients:
            c.close()
    finally:
        for fake in fakes:
            fake.close()


def test_send_and_receive_pair_up(fake):
    with connect(fake, sizes=(1, 0), trainer=False) as clients:
        with pytest.raises(RcssError, match="receive\\(\\) without send\\(\\)"):
            clients.receive()
        clients.send([""])
        with pytest.raises(RcssError, match="send\\(\\) twice"):
            clients.send([""])
        assert clients.receive().index == 1


def test_malformed_messages_are_logged_and_skipped(fake, caplog):
    with connect(fake, sizes=(1, 0), trainer=False) as clients:
        fake.extra = ["(see 3 ((f c) 1", b"\xff\xfe(think\x00", '(hear 3 referee "x)', "(ok move)"]
        with caplog.at_level(logging.WARNING, logger="rcss_bridge.server.clients"):
            cycle = clients.step([""])
        player = clients.players[0]
        assert player.malformed == 3
        assert sum("malformed" in record.message for record in caplog.records) == 3
        assert cycle.players[0][-1] == Ok(command="move")


def test_inbox_is_bounded(fake, monkeypatch):
    monkeypatch.setattr(endpoint, "MAX_MESSAGES", 4)
    with connect(fake, sizes=(1, 0), trainer=False) as clients:
        fake.extra = [f"(hear {t} referee play_on)" for t in range(10)]
        cycle = clients.step([""])
        assert len(cycle.players[0]) == 4
        assert clients.players[0].dropped >= 6
        assert cycle.players[0][-1] == Hear(9, "referee", "play_on")


def test_timeout_names_the_waiting_clients(fake):
    calls = []
    with connect(fake, sizes=(1, 1), liveness=lambda: calls.append(1)) as clients:
        fake.frozen.set()  # the fake takes our (done)s but starts no new cycle
        with pytest.raises(RcssTimeout) as error:
            clients.step(["", ""], timeout_s=0.3)
        assert set(error.value.waiting) == {"home 1", "away 1", "trainer"}
        assert calls  # the server's liveness was checked before blaming a timeout


def test_a_dead_server_wins_over_a_timeout(fake):
    def dead() -> None:
        raise RcssServerDied(-9, "Killed")

    with connect(fake, sizes=(1, 0), trainer=False) as clients:
        clients.liveness = dead
        fake.frozen.set()
        with pytest.raises(RcssServerDied):
            clients.step([""], timeout_s=0.3)


def test_missed_cycle_is_reported_once(transcripts):
    fake = FakeRcss(transcripts, missed_after_s=0.5)
    try:
        with connect(fake, sizes=(1, 1)) as clients:
            time.sleep(1.5)  # the fake runs cycles without our (done)s
            with pytest.raises(RcssMissedCycle) as error:
                clients.step(["", ""])
            assert set(error.value.missed) == {"home 1", "away 1", "trainer"}
            assert error.value.cycle.index == 1
            # The skipped cycles' messages are merged into the reported one.
            sense_bodies = [m for m in error.value.cycle.players[0] if isinstance(m, SenseBody)]
            assert len(sense_bodies) >= 2
            # the count, not a flag: every cycle the fake ran past its (think) (one each 0.5 s)
            assert error.value.cycles >= 2
            assert error.value.cycles >= len(sense_bodies) - 1
            assert clients.step(["", ""]).index == 2  # the next step is normal again
    finally:
        fake.close()


def test_refused_init(transcripts):
    fake = FakeRcss(transcripts, refuse="away")
    try:
        with pytest.raises(RcssInitError, match="no_more_team"):
            connect(fake, sizes=(1, 1))
    finally:
        fake.close()


def test_wrong_side_is_an_error(transcripts):
    fake = FakeRcss(transcripts)
    fake.first_side = "r"  # as if another team already held the left side
    try:
        with pytest.raises(RcssInitError, match="side r"):
            connect(fake, sizes=(1, 0), trainer=False)
    finally:
        fake.close()


def test_no_server_times_out():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as silent:
        silent.bind((HOST, 0))
        port = silent.getsockname()[1]
        with pytest.raises(RcssTimeout, match="init: no answer for trainer"):
            SyncClients.connect(ServerPorts(port, port, port), timeout_s=0.3)


def test_closed_server_port_is_a_disconnect(fake):
    with connect(fake, sizes=(1, 0), trainer=False) as clients:
        fake.to_close.append("home 1")  # the port is gone: the kernel answers with ICMP
        for _ in range(500):
            if fake.to_close:
                time.sleep(0.01)
        with pytest.raises(RcssDisconnected, match="home 1"):
            clients.step([""], timeout_s=2.0)


def test_strangers_cannot_talk_to_an_attached_client(fake):
    with connect(fake, sizes=(1, 0), trainer=False) as clients:
        player = clients.players[0]
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as stranger:
            stranger.sendto(b"(hear 1 referee goal_l_1)\x00", player.sock.getsockname())
        cycle = clients.step([""])
        cycle = clients.step([""])
        assert not any(isinstance(m, Hear) and m.message == "goal_l_1" for m in cycle.players[0])


def test_close_says_bye(fake):
    clients = connect(fake, sizes=(1, 1))
    clients.close()
    clients.close()
    for _ in range(500):
        if all(fake.client(n).received[-1:] == ["(bye)"] for n in ("home 1", "away 1")):
            break
        time.sleep(0.01)
    for name in ("home 1", "away 1"):
        assert fake.client(name).received[-1] == "(bye)"
    with pytest.raises(RcssError, match="closed"):
        clients.step(["", ""])


def test_step_checks_its_arguments(fake):
    with connect(fake, sizes=(1, 0), trainer=False) as clients:
        with pytest.raises(ValueError, match="1 player commands"):
            clients.step(["", ""])
        with pytest.raises(ValueError, match="no trainer"):
            clients.step([""], trainer=["(start)"])


def test_latest():
    messages = (ServerParam({}), PlayerType(0, {}), PlayerType(1, {}))
    assert latest(messages, PlayerType) == PlayerType(1, {})
    assert latest(messages, See) is None


@dataclass
class FakeGuest:
    """A `Guest` whose players the fake's recorded see_globals show (Alpha and Beta, 11 each)."""

    name: str
    size: int
    fake: FakeRcss
    launched_after: list[str] | None = None  # the fake's init datagrams when launched
    fail: bool = False

    def launch(self, ports: ServerPorts) -> None:
        assert ports == self.fake.ports
        self.launched_after = list(self.fake.main_received)

    def check(self) -> None:
        if self.fail:
            raise RcssError(f"{self.name}: its program exited")

    def never_connected(self, connected: int, waited_s: float) -> Exception:
        return RcssError(f"{self.name}: {connected} of {self.size} players")


def test_a_guest_team_is_launched_after_the_left_players_and_waited_for(fake):
    guest = FakeGuest("Beta", 11, fake)
    with connect(fake, sizes=(1, 0), teams=("home", "Beta"), guest=guest) as clients:
        assert guest.launched_after == ["(init (version 19))", "(init home (version 19) (goalie))"]
        assert [p.name for p in clients.players] == ["home 1"]
        cycle = clients.step([commands.dash(40)])  # a normal lockstep cycle follows
        assert latest(cycle.trainer, SeeGlobal) is not None


def test_a_guest_on_the_left_is_launched_before_any_player(fake):
    fake.first_side = "r"  # the fake's first team is our away team: it must get the right
    guest = FakeGuest("Alpha", 11, fake)
    with connect(fake, sizes=(0, 1), teams=("Alpha", "away"), guest=guest) as clients:
        assert guest.launched_after == ["(init (version 19))"]
        assert [(p.side, p.unum) for p in clients.players] == [("r", 1)]


def test_a_guest_that_never_connects_or_fails(fake):
    with pytest.raises(RcssError, match="Gamma: 0 of 2 players"):
        SyncClients.connect(
            fake.ports,
            teams=("home", "Gamma"),
            team_sizes=(1, 0),
            guest=FakeGuest("Gamma", 2, fake),
            timeout_s=1.0,
        )
    guest = FakeGuest("Gamma", 2, fake, fail=True)
    with pytest.raises(RcssError, match="its program exited"):
        connect(fake, sizes=(1, 0), teams=("home", "Gamma"), guest=guest)
    with pytest.raises(ValueError, match="0 players of ours"):
        connect(fake, sizes=(1, 1), teams=("home", "Beta"), guest=FakeGuest("Beta", 1, fake))
    with pytest.raises(ValueError, match="trainer and eye on"):
        connect(fake, sizes=(1, 0), teams=("home", "Beta"), trainer=False,
                guest=FakeGuest("Beta", 1, fake))  # fmt: skip


def test_parked_clients_keep_the_server_cycling(fake):
    fake.missed_after_s = 0.3  # a client that does not answer in 0.3 s misses the cycle
    with connect(fake, sizes=(1, 1)) as clients:
        home = fake.client("home 1")
        clients.park()
        with pytest.raises(RcssError, match="while parked"):
            clients.send(["", ""])
        start = home.cycle
        for _ in range(10):
            time.sleep(0.05)
            clients.keep_alive()
        assert home.cycle - start >= 5  # the server ran on, answered by (done) alone
        assert home.received[-1] == "(done)"
        clients.unpark()
        clients.unpark()  # safe to repeat
        cycle = clients.step([commands.dash(10), ""])  # not a missed cycle
        assert home.received[-1] == "(dash 10)(done)"
        assert cycle.index == 1
    with connect(fake, sizes=(1, 0), trainer=False) as clients:
        with pytest.raises(RcssError, match="without park"):
            clients.keep_alive()
        clients.send([""])
        with pytest.raises(RcssError, match="between send"):
            clients.park()
        clients.receive()
