"""One UDP client of rcssserver: a non-blocking loopback socket, first talking to the server's
init port, then (`attach`) only to the dedicated port the server replied from.

`receive` reads what has arrived, parses it with `rcss_bridge.protocol.parse.parse_message` (a
malformed datagram is logged, counted in `malformed` and skipped) and files it in `inbox`;
each `(think)` closes the inbox into `batches`, one per cycle. Parameters from the handshake
are kept (`server_param`, `player_param`, `player_types`). Buffers are bounded: at most
`MAX_READS` datagrams per `receive`, `MAX_MESSAGES` per cycle and `MAX_BATCHES` cycles.
`rcss_bridge.server.clients.SyncClients` steps many of these in lockstep.
"""

from __future__ import annotations

import logging
import select
import socket
from collections.abc import Sequence

from rcss_bridge.protocol.messages import (
    CoachInit,
    ErrorMessage,
    InitReply,
    Message,
    PlayerParam,
    PlayerType,
    ServerParam,
    Side,
    WarningMessage,
)
from rcss_bridge.protocol.parse import parse_message
from rcss_bridge.protocol.sexp import ProtocolError
from rcss_bridge.server.process import RcssError

logger = logging.getLogger(__name__)

MAX_DATAGRAM = 65536
MAX_MESSAGES = 512  # per client and cycle; older ones are dropped beyond this
MAX_READS = 256  # datagrams read from one socket before the others get their turn
MAX_BATCHES = 64  # unanswered cycles kept per client
SEND_TIMEOUT_S = 1.0
_THINK = b"(think)"
_REPLIES = (InitReply, CoachInit, ErrorMessage)  # what may answer an (init ...)


class RcssTimeout(RcssError):
    """The server did not answer in time; `waiting` names the clients still waiting."""

    def __init__(self, what: str, waiting: Sequence[str]) -> None:
        self.waiting = tuple(waiting)
        super().__init__(f"{what}: no answer for {', '.join(self.waiting)}")


class ClientEndpoint:
    """One UDP socket talking to one server port, first the init port, then its own port."""

    def __init__(self, name: str, host: str, port: int) -> None:
        self.name = name
        self.host = host
        self.port = port  # where datagrams go: the init port until `attach`
        self.attached = False
        self.init_reply: InitReply | CoachInit | ErrorMessage | None = None
        self.reply_port: int | None = None  # the port the init reply came from
        self.malformed = 0  # datagrams that did not parse
        self.dropped = 0  # messages dropped because a cycle held more than MAX_MESSAGES
        self.inbox: list[Message] = []  # since the last (think)
        self.batches: list[list[Message]] = []  # completed cycles not yet handed out
        self.server_param: ServerParam | None = None
        self.player_param: PlayerParam | None = None
        self.player_types: dict[int, PlayerType] = {}
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, 0))
        self.sock.setblocking(False)

    def send(self, text: str) -> None:
        """One datagram, NUL-terminated as the server expects."""
        data = text.encode() + b"\x00"
        try:
            self._send(data)
        except BlockingIOError:  # the socket buffer is full: wait for room once
            _, writable, _ = select.select([], [self.sock], [], SEND_TIMEOUT_S)
            if not writable:
                raise RcssTimeout("send", [self.name]) from None
            self._send(data)

    def _send(self, data: bytes) -> None:
        if self.attached:
            self.sock.send(data)
        else:
            self.sock.sendto(data, (self.host, self.port))

    def attach(self) -> None:
        """Talk only to the port the init reply came from (the server's port for this client)."""
        if self.reply_port is None:
            raise RcssError(f"{self.name}: no init reply to attach to")
        self.sock.connect((self.host, self.reply_port))
        self.port, self.attached = self.reply_port, True

    def receive(self) -> int:
        """Read the waiting datagrams (at most `MAX_READS`); each `(think)` closes the inbox
        into `batches`. Returns how many `(think)`s came."""
        thinks = 0
        for _ in range(MAX_READS):
            try:
                data, sender = self.sock.recvfrom(MAX_DATAGRAM)
            except BlockingIOError:
                break
            if data.startswith(_THINK) and not data[len(_THINK) :].strip(b"\x00 \n"):
                thinks += 1
                self.batches.append(self.inbox)
                self.inbox = []
                del self.batches[:-MAX_BATCHES]
                continue
            try:
                message = parse_message(data)
            except ProtocolError as error:
                self.malformed += 1
                logger.warning("%s: skipping a malformed message: %s", self.name, error)
                continue
            if not self.attached and self.init_reply is None and isinstance(message, _REPLIES):
                self.init_reply, self.reply_port = message, sender[1]
            self._keep(message)
        return thinks

    def take_batches(self) -> list[list[Message]]:
        batches, self.batches = self.batches, []
        return batches

    def _keep(self, message: Message) -> None:
        if isinstance(message, ServerParam):
            self.server_param = message
        elif isinstance(message, PlayerParam):
            self.player_param = message
        elif isinstance(message, PlayerType):
            self.player_types[message.id] = message
        elif isinstance(message, ErrorMessage | WarningMessage) and self.attached:
            logger.warning("%s: the server says %s", self.name, message)
        if len(self.inbox) >= MAX_MESSAGES:
            self.inbox.pop(0)
            self.dropped += 1
            if self.dropped == 1:
                logger.warning("%s: over %d messages in a cycle", self.name, MAX_MESSAGES)
        self.inbox.append(message)

    def close(self) -> None:
        self.sock.close()


class PlayerClient(ClientEndpoint):
    """A player: its team, requested goalie role, and the side and unum the server gave it."""

    def __init__(self, host: str, port: int, *, team: str, goalie: bool) -> None:
        super().__init__(f"{team} player", host, port)
        self.team = team
        self.goalie = goalie
        self.side: Side | None = None
        self.unum = 0
