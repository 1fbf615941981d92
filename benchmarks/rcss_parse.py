"""Parsing the server's messages: the general S-expression parser against the fast readers of
the per-cycle messages (`rcss_bridge.protocol.fast`), on what real games send.

    python benchmarks/rcss_parse.py            # about a minute, rcssserver 19 on PATH

It plays games with random actions on rcssserver (2v2: 2 games x 300 cycles; 11v11: 1 game x
150 cycles), keeps every datagram the bridge received, then parses them all with
`parse_message(text, fast=False)` and with the fast readers, each five times in turn, and
prints the best CPU time of each per datagram, by message type and in all (both readings are
checked equal first). The parse was about a third of a 2v2 collection step (a py-spy profile
of 8 games with random actions).
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np

import rcss_bridge.server.endpoint as endpoint
from football_env.params import EnvParams
from mappo.config.simulator import SimulatorConfig, make_vector_env
from rcss_bridge.protocol.parse import parse_message

REPEATS = 5
SIZES = ((2, 2, 300), (11, 1, 150))  # team size, games, cycles


def record(team_size: int, games: int, cycles: int) -> list[bytes]:
    """Every datagram the bridge parses while `games` games run `cycles` random steps."""
    received: list[bytes] = []
    parse = endpoint.parse_message

    def keep(data: bytes) -> object:
        received.append(bytes(data))
        return parse(data)

    endpoint.parse_message = keep  # type: ignore[assignment]
    try:
        params = EnvParams(team_sizes=(team_size, team_size))
        env = make_vector_env(SimulatorConfig(name="rcss"), games, params, seed=0)
        try:
            env.reset()
            rng = np.random.default_rng(0)
            for _ in range(cycles):
                actions = rng.uniform(-1, 1, (games, team_size, 2)).astype(np.float32)
                env.step(actions, actions.copy())
        finally:
            env.close()
    finally:
        endpoint.parse_message = parse  # type: ignore[assignment]
    return received


def best_seconds(datagrams: list[bytes], *, fast: bool) -> float:
    best = float("inf")
    for _ in range(REPEATS):
        start = time.process_time()
        for data in datagrams:
            parse_message(data, fast=fast)
        best = min(best, time.process_time() - start)
    return best


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    rows = []
    for team_size, games, cycles in SIZES:
        datagrams = record(team_size, games, cycles)
        for data in datagrams:
            if parse_message(data) != parse_message(data, fast=False):
                raise SystemExit(f"rcss_parse: the two readings differ on {data[:120]!r}")
        by_head: dict[str, list[bytes]] = defaultdict(list)
        for data in datagrams:
            by_head[data.split(b" ", 1)[0].lstrip(b"(").decode()].append(data)
        groups = sorted(by_head.items(), key=lambda item: -len(item[1]))[:4]
        for head, group in [*groups, ("all", datagrams)]:
            general = best_seconds(group, fast=False)
            fast = best_seconds(group, fast=True)
            rows.append((f"{team_size}v{team_size}", head, len(group), general, fast))
    print("| game | message | datagrams | general µs | fast µs | speed-up |")
    print("|---|---|---:|---:|---:|---:|")
    for game, head, count, general, fast in rows:
        print(
            f"| {game} | {head} | {count:,} | {general / count * 1e6:.1f} | "
            f"{fast / count * 1e6:.1f} | {general / fast:.2f}x |"
        )


if __name__ == "__main__":
    main()
