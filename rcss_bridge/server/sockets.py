"""`ClientSockets`: the sockets of one server's clients, read together and answered.

Every socket is registered with one selector; `_pump` reads whatever arrived on any of them
(a closed server port, ICMP refused, is `RcssDisconnected`), `_answer` replies `(done)` to
each waiting `(think)`, and `_collect` hands out one `Cycle`: each client's messages since
its last one. `SyncClients` builds the lockstep protocol on these.
"""

from __future__ import annotations

import selectors
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NoReturn

from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import Message
from rcss_bridge.server.endpoint import ClientEndpoint, PlayerClient, RcssTimeout
from rcss_bridge.server.process import RcssError

LIVENESS_EVERY_S = 0.5  # while waiting, check the server process this often


class RcssDisconnected(RcssError):
    """A client's server port refuses datagrams: the server is gone."""


@dataclass(frozen=True)
class Cycle:
    """What each client received in one cycle, up to and without its `(think)`.

    `index` counts steps since `connect` (0: the cycle `connect` ends in).
    """

    index: int
    players: tuple[tuple[Message, ...], ...]  # [P] in SyncClients.players order
    trainer: tuple[Message, ...]


class ClientSockets:
    """Players (left team first, each by uniform number) and a trainer: their sockets.

    `eye`: the trainer receives a `(think)` each cycle and is stepped like the players;
    `liveness` raises when the server process is gone (checked whenever nothing came).
    """

    def __init__(
        self,
        players: Sequence[PlayerClient],
        trainer: ClientEndpoint | None,
        *,
        eye: bool,
        liveness: Callable[[], None] | None = None,
    ) -> None:
        self.players = tuple(players)
        self.trainer = trainer
        self.eye = eye
        self.liveness = liveness
        self._all = [*self.players, *([trainer] if trainer is not None else [])]
        # Who must receive a (think) each cycle: the trainer only with its eye on.
        self._stepped = [*self.players, *([trainer] if trainer is not None and eye else [])]
        self._selector = selectors.DefaultSelector()
        for client in self._all:
            self._selector.register(client.sock, selectors.EVENT_READ, client)
        self.cycles = 0  # cycles stepped (`Cycle.index`)

    def close_sockets(self) -> None:
        for client in self._all:
            self._selector.unregister(client.sock)
            client.close()
        self._selector.close()

    def _wait(self, timeout_s: float, *, answer: bool = False) -> None:
        """`_pump` for at most `LIVENESS_EVERY_S`; if nothing came, check the server is alive
        (a killed server may take the datagrams sent just before its death without a reply)."""
        if not self._pump(min(timeout_s, LIVENESS_EVERY_S), answer=answer) and self.liveness:
            self.liveness()

    def _pump(self, timeout_s: float, *, answer: bool = False) -> int:
        """Read what arrives within `timeout_s`; with `answer`, reply `(done)` at once to every
        attached client's (think) (while others are still being initialised)."""
        ready = self._selector.select(max(timeout_s, 0.0))
        for key, _ in ready:
            client: ClientEndpoint = key.data
            try:
                client.receive()
            except ConnectionRefusedError:
                self._fail_disconnected(client)
        if answer:
            self._answer()
        return len(ready)

    def _answer(self) -> None:
        """Reply `(done)` to every attached client's waiting (think)s, dropping their messages."""
        for client in self._stepped:
            if client.batches and client.attached:
                client.batches.clear()
                self._send(client, commands.done())

    def _collect(self) -> Cycle:
        def merged(client: ClientEndpoint | None) -> tuple[Message, ...]:
            if client is None:
                return ()
            batches = client.take_batches()
            return tuple(message for batch in batches for message in batch)

        trainer = merged(self.trainer) if self.eye else self._drain_trainer()
        players = tuple(merged(player) for player in self.players)
        return Cycle(index=self.cycles, players=players, trainer=trainer)

    def _drain_trainer(self) -> tuple[Message, ...]:
        """Without the eye the trainer gets no (think): hand out whatever it received."""
        if self.trainer is None:
            return ()
        messages = tuple(self.trainer.inbox)
        self.trainer.inbox = []
        return messages

    def _send(self, client: ClientEndpoint, text: str) -> None:
        try:
            client.send(text)
        except ConnectionRefusedError:
            self._fail_disconnected(client)

    def _fail_timeout(self, what: str, waiting: Sequence[ClientEndpoint]) -> NoReturn:
        if self.liveness is not None:
            self.liveness()
        raise RcssTimeout(what, [client.name for client in waiting])

    def _fail_disconnected(self, client: ClientEndpoint) -> NoReturn:
        if self.liveness is not None:
            self.liveness()
        raise RcssDisconnected(f"{client.name}: the server port {client.port} refuses datagrams")
