"""One naive player (`rcss_bridge.naive.NaivePlayer`) as a program of its own: a RoboCup
client that connects to rcssserver, plays from its own messages in synchronous mode and
exits when the server goes quiet. examples/rcss_naive_team/start.sh starts a team of them
the way helios-base's start.sh starts its players, so the bridge's external-team path
(`rcss_bridge.server.external`) runs anywhere rcssserver does.

    python -m rcss_bridge.naive_client --host 127.0.0.1 --port 6000 --team away --goalie

Each `(think)` is answered with the cycle's command and `(done)`; the first with a change of
view width too (`--view-width`, wide: the bridge's default). Exit codes: 0 when the server
stopped answering (`--idle-timeout-s`) or closed its port, 1 when it refused the init.
"""

from __future__ import annotations

import argparse
import logging
import select
import sys
import time

from rcss_bridge.naive import NaivePlayer
from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import ErrorMessage, InitReply
from rcss_bridge.server.endpoint import PlayerClient

logger = logging.getLogger("rcss_bridge.naive_client")

INIT_TIMEOUT_S = 10.0


def play(
    *,
    host: str,
    port: int,
    team: str,
    goalie: bool = False,
    view_width: str = "wide",
    idle_timeout_s: float = 10.0,
) -> int:
    """Connect one player and play until the server goes quiet; the exit code."""
    client = PlayerClient(host, port, team=team, goalie=goalie)
    try:
        client.send(commands.init_player(team, goalie=goalie))
        deadline = time.monotonic() + INIT_TIMEOUT_S
        while client.init_reply is None:
            if time.monotonic() >= deadline or not _readable(client, deadline - time.monotonic()):
                logger.error("%s: no init reply from %s:%d", team, host, port)
                return 1
            client.receive()
        reply = client.init_reply
        if not isinstance(reply, InitReply):
            text = reply.text if isinstance(reply, ErrorMessage) else str(reply)
            logger.error("%s: the server refused the init: %s", team, text)
            return 1
        client.attach()
        player = NaivePlayer(side=reply.side)
        first = True
        while _readable(client, idle_timeout_s):
            try:
                client.receive()
            except ConnectionRefusedError:
                break  # the server is gone
            for messages in client.take_batches():
                view = commands.change_view(view_width) if first else ""
                client.send(view + player.act(messages) + commands.done())
                first = False
        return 0
    finally:
        client.close()


def _readable(client: PlayerClient, timeout_s: float) -> bool:
    ready, _, _ = select.select([client.sock], [], [], max(timeout_s, 0.0))
    return bool(ready)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=6000, help="the server's player port")
    parser.add_argument("--team", required=True, help="the team name")
    parser.add_argument("--goalie", action="store_true", help="connect as the goalie")
    parser.add_argument("--view-width", default="wide", choices=commands.VIEW_WIDTHS)
    parser.add_argument("--idle-timeout-s", type=float, default=10.0)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    return play(
        host=args.host,
        port=args.port,
        team=args.team,
        goalie=args.goalie,
        view_width=args.view_width,
        idle_timeout_s=args.idle_timeout_s,
    )


if __name__ == "__main__":
    sys.exit(main())
