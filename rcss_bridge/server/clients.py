"""UDP clients for rcssserver 19 in synchronous mode: players and the trainer in lockstep.

    with RcssServer() as server:
        clients = SyncClients.connect(server.ports, team_sizes=(11, 11),
                                      liveness=server.ensure_alive)
        cycle = clients.step([""] * 22, trainer=[commands.start()])
        cycle = clients.step([commands.dash(80)] * 22)
        latest(cycle.players[0], SenseBody)   # player 0's body state this cycle
        clients.send([commands.dash(80)] * 22)  # step in two halves: the server runs its
        cycle = clients.receive()               # cycle while the caller does other work

One `step` sends every player's commands plus `(done)` (the trainer's commands one per datagram,
then its `(done)`: with the eye on the server waits for it too), then waits until every client
has received its next `(think)`. Counting `(think)`s is the only reliable cycle count: the
server time stays put before kick-off and in stoppages.

| event                                   | what happens                                   |
|-----------------------------------------|------------------------------------------------|
| no `(think)` for a client in time       | `RcssTimeout` (or `RcssServerDied` from `liveness`) |
| two `(think)`s for a client in one step | `RcssMissedCycle` (the server ran a cycle without us) |
| a closed server port (ICMP refused)     | `RcssDisconnected` (or `RcssServerDied`)       |
| the server refuses an `(init ...)`      | `RcssInitError` with the server's reason       |
| a malformed datagram                    | logged and skipped (`ClientEndpoint.malformed`) |
| a guest team's players never all connect | the guest's `never_connected` error           |

A `Guest` is a team whose players are not these clients, e.g. an external RoboCup team
(`rcss_bridge.server.external.ExternalTeam`): `connect` launches it when its side is the next
to fill (before the players when it is the first team, after them otherwise) and answers every
cycle until the trainer's see_global shows all its players.

Every socket is bound to the loopback host and non-blocking; after `(init ...)` each client
talks only to the dedicated port the server replied from (the socket is connected to it, so
datagrams from elsewhere are dropped and a dead server shows up as refused). Each client keeps
at most `rcss_bridge.server.endpoint.MAX_MESSAGES` messages per cycle.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Sequence
from typing import Protocol

from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import (
    CoachInit,
    ErrorMessage,
    InitReply,
    Message,
    SeeGlobal,
    latest,
)
from rcss_bridge.server.endpoint import ClientEndpoint, PlayerClient, RcssTimeout
from rcss_bridge.server.process import RcssError, ServerPorts
from rcss_bridge.server.sockets import LIVENESS_EVERY_S, ClientSockets, Cycle, RcssDisconnected

__all__ = [
    "ClientEndpoint",
    "Cycle",
    "Guest",
    "PlayerClient",
    "RcssDisconnected",
    "RcssInitError",
    "RcssMissedCycle",
    "RcssTimeout",
    "SyncClients",
]

DEFAULT_TEAMS = ("home", "away")
STEP_TIMEOUT_S = 5.0  # the server itself gives up on a client after 1.25 s
CONNECT_TIMEOUT_S = 20.0
SETTLE_S = 0.2  # connect: how long one cycle's (think)s may take to reach every client


class RcssMissedCycle(RcssError):
    """Some clients saw more than one `(think)` in one step: the server ran `cycles` cycles
    without their commands. `cycle` holds everything received (the next step runs normally)."""

    def __init__(self, cycle: Cycle, missed: Sequence[str], cycles: int = 1) -> None:
        self.cycle = cycle
        self.missed = tuple(missed)
        self.cycles = cycles
        super().__init__(
            f"cycle {cycle.index}: the server ran {cycles} cycle(s) without "
            f"{', '.join(self.missed)}"
        )


class RcssInitError(RcssError):
    """The server refused a client's `(init ...)`, e.g. `no_more_team`."""


class Guest(Protocol):
    """A team on the server that these clients do not play (`ExternalTeam` is one)."""

    name: str  # its server team name
    size: int  # its players

    def launch(self, ports: ServerPorts) -> None:
        """Start its players against the server on `ports`."""

    def check(self) -> None:
        """Raise if it failed (its program exited with an error)."""

    def never_connected(self, connected: int, waited_s: float) -> Exception:
        """The error for `connected` players of `size` after `waited_s` seconds."""
        ...


class SyncClients(ClientSockets):
    """Players (left team first, each by uniform number) and a trainer, stepped in lockstep.

    Build it with `connect`, which ends in a cycle where every client holds an unanswered
    `(think)`; `current` is what they received in it, `step` answers it and waits for the next.
    """

    # the lockstep's state (the sockets are `ClientSockets`'), set as it goes
    _current: Cycle | None = None  # the cycle the clients are in
    _behind: list[int] | None = None  # between send and receive: (think)s before
    _parked = False  # between park and unpark: keep_alive answers every (think)
    _closed = False

    @classmethod
    def connect(
        cls,
        ports: ServerPorts,
        *,
        teams: tuple[str, str] = DEFAULT_TEAMS,
        team_sizes: tuple[int, int] = (11, 11),
        goalies: bool = True,
        trainer: bool = True,
        eye: bool = True,
        ear: bool = True,
        liveness: Callable[[], None] | None = None,
        timeout_s: float = CONNECT_TIMEOUT_S,
        guest: Guest | None = None,
    ) -> SyncClients:
        """Connect the trainer, then `team_sizes` players per team (unum 1 the goalie when
        `goalies`), to a fresh server; the first team gets the left side. A `guest` plays
        the team of `teams` with its name (0 players of the clients' own there)."""
        if not all(0 <= size <= 11 for size in team_sizes):
            raise ValueError(f"team sizes must be 0..11, got {team_sizes}")
        if teams[0] == teams[1]:
            raise ValueError(f"the two teams need different names, got {teams}")
        if guest is not None:
            if guest.name not in teams or team_sizes[teams.index(guest.name)]:
                raise ValueError(
                    f"guest team {guest.name!r} must be one of {teams} with 0 players of ours"
                )
            if not (trainer and eye):
                raise ValueError("a guest team is seen through the trainer: trainer and eye on")
        coach = ClientEndpoint("trainer", ports.host, ports.trainer) if trainer else None
        players = [
            PlayerClient(ports.host, ports.player, team=team, goalie=goalies and unum == 1)
            for team, size in zip(teams, team_sizes, strict=True)
            for unum in range(1, size + 1)
        ]
        clients = cls(players, coach, eye=eye and trainer, liveness=liveness)
        guest_left = guest is not None and guest.name == teams[0]
        left = teams[0] if team_sizes[0] or guest_left else teams[1]
        try:
            clients._handshake(
                ports, left=left, guest=guest, ear=ear, deadline=time.monotonic() + timeout_s
            )
        except BaseException:
            clients.close()
            raise
        return clients

    def __enter__(self) -> SyncClients:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def current(self) -> Cycle:
        """The messages of the cycle the clients are in (what the last step returned)."""
        assert self._current is not None, "connect() ends in a cycle"
        return self._current

    def step(
        self,
        player_commands: Sequence[str],
        trainer: Sequence[str] = (),
        *,
        timeout_s: float = STEP_TIMEOUT_S,
    ) -> Cycle:
        """Send each player's commands (e.g. `"(dash 80)"`, `""` for none) with `(done)`,
        the trainer's commands, and wait for the next cycle: `send`, then `receive`."""
        self.send(player_commands, trainer)
        return self.receive(timeout_s=timeout_s)

    def send(self, player_commands: Sequence[str], trainer: Sequence[str] = ()) -> None:
        """The first half of `step`: send this cycle's commands and return at once, so that
        several servers run their cycles while the caller sends to the others (`receive`
        waits for the cycle)."""
        if len(player_commands) != len(self.players):
            raise ValueError(
                f"{len(self.players)} player commands needed, got {len(player_commands)}"
            )
        if self._closed:
            raise RcssError("the clients are closed")
        if self.trainer is None and trainer:
            raise ValueError("trainer commands given but no trainer is connected")
        if self._behind is not None:
            raise RcssError("send() twice without receive(): the cycle is still running")
        if self._parked:
            raise RcssError("send() while parked: unpark() first")
        # (think)s already here mean the server ran cycles without us: those cycles' messages
        # are merged into this one and the step reports them as missed.
        self._pump(0.0)
        self._behind = [len(client.batches) for client in self._stepped]
        if self.trainer is not None:
            for command in trainer:
                self._send(self.trainer, command)
            if self.eye:
                self._send(self.trainer, commands.done())
        for player, command in zip(self.players, player_commands, strict=True):
            self._send(player, command + commands.done())

    def receive(self, *, timeout_s: float = STEP_TIMEOUT_S) -> Cycle:
        """The second half of `step`: wait (at most `timeout_s`) for the cycle that `send`
        started and return what every client received in it."""
        behind, self._behind = self._behind, None
        if behind is None:
            raise RcssError("receive() without send(): no cycle is running")
        deadline = time.monotonic() + timeout_s
        while True:
            waiting = [
                client
                for client, old in zip(self._stepped, behind, strict=True)
                if len(client.batches) <= old
            ]
            if not waiting:
                break
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self._fail_timeout(f"cycle {self.cycles + 1}", waiting)
            self._wait(remaining)
        # A stall past the server's 1.25 s may have let it start yet another cycle while we
        # read: pick up the (think)s already here so the step reports every missed client.
        self._pump(0.0)
        self.cycles += 1
        missed = [client.name for client in self._stepped if len(client.batches) > 1]
        extra = max((len(client.batches) - 1 for client in self._stepped), default=0)
        self._current = self._collect()
        if missed:
            raise RcssMissedCycle(self._current, missed, cycles=extra)
        return self._current

    def park(self) -> None:
        """Answer the cycle the clients are in with `(done)` alone and let the server run on
        (`keep_alive` answers its next cycles) while the caller does something long: the
        server exits after 20 cycles in a row that waited 1.25 s for someone's `(done)`."""
        if self._behind is not None:
            raise RcssError("park() between send() and receive(): the cycle is still running")
        if self._parked:
            return
        self._parked = True
        for client in self._stepped:
            client.batches.clear()
            self._send(client, commands.done())

    def keep_alive(self) -> int:
        """While parked: answer every `(think)` that came with `(done)`, dropping what the
        cycles showed; the number of cycles answered. Call it well within 1.25 s."""
        if not self._parked:
            raise RcssError("keep_alive() without park()")
        self._pump(0.0)
        cycles = max((len(client.batches) for client in self._stepped), default=0)
        self._answer()
        return cycles

    def unpark(self, *, timeout_s: float = STEP_TIMEOUT_S) -> None:
        """Stop answering and wait for a cycle that reaches every client (as `connect` ends);
        `current` is what it showed."""
        if not self._parked:
            return
        self._parked = False
        self._align(time.monotonic() + timeout_s)

    def close(self) -> None:
        """Say `(bye)` for every player and close the sockets; safe to repeat."""
        if self._closed:
            return
        self._closed = True
        for player in self.players:
            if player.attached:
                with contextlib.suppress(OSError):  # the server may be gone already
                    player.send(commands.bye())
        self.close_sockets()

    # Internals.

    def _handshake(
        self, ports: ServerPorts, *, left: str, guest: Guest | None, ear: bool, deadline: float
    ) -> None:
        if self.trainer is not None:
            self._init([self.trainer], [commands.init_trainer()], deadline, _trainer_accepted)
            if self.eye:
                self._send(self.trainer, commands.eye(True))
            if ear:
                self._send(self.trainer, commands.ear(True))
        if guest is not None and guest.name == left:
            self._seat(guest, ports, deadline)
        if self.players:
            # The first team to connect gets the left side: its first player goes alone.
            inits = [commands.init_player(p.team, goalie=p.goalie) for p in self.players]
            accept = _player_accepted(left)
            self._init(self.players[:1], inits[:1], deadline, accept)
            self._init(self.players[1:], inits[1:], deadline, accept)
            self.players = tuple(sorted(self.players, key=lambda p: (p.side != "l", p.unum)))
            self._stepped = [*self.players, *self._stepped[len(self.players) :]]
        if guest is not None and guest.name != left:
            self._seat(guest, ports, deadline)
        self._align(deadline)

    def _seat(self, guest: Guest, ports: ServerPorts, deadline: float) -> None:
        """Launch `guest` and answer every cycle until the trainer sees all its players."""
        assert self.trainer is not None
        guest.launch(ports)
        start = time.monotonic()
        while True:
            came = self._pump(min(max(deadline - time.monotonic(), 0.0), LIVENESS_EVERY_S))
            seen = _team_count(self.trainer, guest.name)
            self._answer()
            if seen >= guest.size:
                return
            guest.check()
            if time.monotonic() >= deadline:
                raise guest.never_connected(seen, time.monotonic() - start)
            if not came and self.liveness is not None:
                self.liveness()

    def _init(
        self,
        clients: Sequence[ClientEndpoint],
        inits: Sequence[str],
        deadline: float,
        accept: Callable[[ClientEndpoint, Message], None],
    ) -> None:
        """Send each client its init and wait for every reply; thinks are answered at once."""
        for client, init in zip(clients, inits, strict=True):
            client.send(init)
        pending = dict(zip(clients, inits, strict=True))
        while pending:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self._fail_timeout("init", list(pending))
            self._wait(remaining, answer=True)
            for client in [client for client in pending if client.init_reply is not None]:
                reply = client.init_reply
                if isinstance(reply, ErrorMessage):
                    raise RcssInitError(
                        f"{client.name}: the server refused {pending.pop(client)}: {reply.text}"
                    )
                assert reply is not None
                accept(client, reply)
                client.attach()
                del pending[client]
                if client.batches and client in self._stepped:  # a (think) before the reply
                    client.batches.clear()
                    self._send(client, commands.done())

    def _align(self, deadline: float) -> None:
        """Answer (think)s until one cycle reaches every stepped client together."""
        first_waiting: float | None = None
        while True:
            waiting = [client for client in self._stepped if client.batches]
            if len(waiting) == len(self._stepped):
                break
            now = time.monotonic()
            if waiting and first_waiting is None:
                first_waiting = now
            if first_waiting is not None and now - first_waiting > SETTLE_S:
                for client in waiting:  # a cycle that reached only some: let it pass
                    client.batches.clear()
                    self._send(client, commands.done())
                first_waiting = None
            if now >= deadline:
                self._fail_timeout("connect", [c for c in self._stepped if not c.batches])
            self._wait(min(deadline - now, SETTLE_S / 4))
        self._current = self._collect()


def _team_count(trainer: ClientEndpoint, team: str) -> int:
    """Players of `team` in the trainer's latest see_global (0 before the first)."""
    messages = [*(m for batch in trainer.batches for m in batch), *trainer.inbox]
    view = latest(messages, SeeGlobal)
    return 0 if view is None else sum(player.team == team for player in view.players)


def _trainer_accepted(client: ClientEndpoint, reply: Message) -> None:
    if not isinstance(reply, CoachInit) or reply.side is not None:
        raise RcssInitError(f"{client.name}: unexpected init reply {reply}")


def _player_accepted(left_team: str) -> Callable[[ClientEndpoint, Message], None]:
    """Check a player's init reply (`left_team` must get the left side) and keep its unum."""

    def accept(client: ClientEndpoint, reply: Message) -> None:
        assert isinstance(client, PlayerClient)
        if not isinstance(reply, InitReply):
            raise RcssInitError(f"{client.name}: unexpected init reply {reply}")
        expected = "l" if client.team == left_team else "r"
        if reply.side != expected:
            raise RcssInitError(
                f"{client.team} got side {reply.side}, expected {expected}: is another team "
                "already on this server?"
            )
        client.side, client.unum = reply.side, reply.unum
        client.name = f"{client.team} {reply.unum}"

    return accept
