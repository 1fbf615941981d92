"""football_env against the RoboCup 2D server bridge, in one run: env steps per second at
1v1, 2v2 and 11v11, with random actions and with the default policy network deciding.

    python benchmarks/rcss_vs_football_env.py                  # about a minute
    python benchmarks/rcss_vs_football_env.py --cycles 1000 --sizes 11

What is timed, per team size and actor (after a warm-up of `--warmup` steps):
- `VectorFootballEnv(1 game, copy=False).step`, and `VectorFootballEnv(64 games)` for context
  (its rate counts game steps: 64 per call), for at least `--cycles` steps and
  `--min-seconds`;
- `RCSSVectorEnv(1 game).step` (rcssserver 19 in synchronous mode, one UDP client per player
  plus the trainer, football_env's `[move, rotate]` actions in `simple` mode, `see` vision)
  for `--cycles` server cycles; its server starts before the clock does.
Both auto-reset finished episodes inside `step` (400 steps each, as in training).

Actors: `random`, uniform actions drawn from a pre-generated pool; `policy`, the default
network (`mappo.networks.Policy(NetworkConfig())`, random weights: the cost does not depend on
them), one batched forward per team per step (`PolicyPlayer`), on the CPU with one torch
thread, sampling its actions; its time is part of each step.

The clock is wall time for every figure (`time.perf_counter`): the server is another process,
so this process's CPU time would leave it out. The machine's load average before and after is
printed: on a shared machine every figure is a lower bound, the server's the most.
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import shutil
import sys
import time
from collections.abc import Callable

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np
import torch

from football_env import AWAY, HOME, EnvParams
from football_env.observation import Observation
from football_env.vector_env import VectorEnv
from mappo.algorithm.players import PolicyPlayer
from mappo.config.learning import NetworkConfig
from mappo.config.simulator import FOOTBALL_ENV, SimulatorConfig, make_vector_env
from mappo.networks.policy import Policy

ACTORS = ("random", "policy")
SIZES = (1, 2, 11)
BATCH = 64  # football_env's batched figure
POOL = 64  # random actions drawn ahead, cycled
# The paper (Smit et al. 2023): its env against its RoboCup server wrapper at 11v11.
PAPER_RATIO = {"random": 25.0, "policy": 14.0}

Actor = Callable[[Observation, np.ndarray], np.ndarray]  # obs [B, N, ...], starts [B] -> [B, N, 2]


def make_actor(kind: str, *, policy: Policy, num_games: int, team_size: int, seed: int) -> Actor:
    """One team's actions each step: from a pool of uniform draws, or one policy forward."""
    if kind == "random":
        pool = np.random.default_rng(seed).uniform(-1, 1, (POOL, num_games, team_size, 2))
        draws = itertools.cycle(pool)  # [B, N, 2] each
        return lambda obs, starts: next(draws)
    player = PolicyPlayer(
        policy,
        num_games=num_games,
        team_size=team_size,
        generator=torch.Generator().manual_seed(seed),
    )
    return player.act


def steps_per_second(
    env: VectorEnv,
    actors: tuple[Actor, Actor],
    *,
    steps: int,
    warmup: int,
    min_seconds: float = 0.0,
) -> float:
    """Env steps per second (wall clock) of `steps` or more steps, at least `min_seconds`,
    after `warmup` steps; the env is reset first (servers start there)."""
    out = env.reset(seed=0)
    starts = np.ones(env.num_games, dtype=bool)  # [B]

    def step() -> None:
        nonlocal out, starts
        home = actors[HOME](out.obs[HOME], starts)
        away = actors[AWAY](out.obs[AWAY], starts)
        out = env.step(home, away)
        starts = out.done

    for _ in range(warmup):
        step()
    done = 0
    begin = time.perf_counter()
    while done < steps or time.perf_counter() - begin < min_seconds:
        step()
        done += 1
    return done / (time.perf_counter() - begin)


def measure(
    simulator: SimulatorConfig,
    num_games: int,
    team_size: int,
    actor: str,
    policy: Policy,
    *,
    steps: int,
    warmup: int,
    min_seconds: float = 0.0,
) -> float:
    """Game steps per second: env steps per second times `num_games`."""
    params = EnvParams.for_team_size(team_size)
    env = make_vector_env(simulator, num_games, params, seed=0)
    actors = (
        make_actor(actor, policy=policy, num_games=num_games, team_size=team_size, seed=1),
        make_actor(actor, policy=policy, num_games=num_games, team_size=team_size, seed=2),
    )
    try:
        rate = steps_per_second(env, actors, steps=steps, warmup=warmup, min_seconds=min_seconds)
    finally:
        env.close()
    failures = getattr(env, "failures", 0)
    if failures:
        print(f"  ({failures} server episodes broke off at {team_size}v{team_size} {actor})")
    return rate * num_games


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"{one:.2f} (1 min), {five:.2f} (5 min)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=400, help="server cycles per figure")
    parser.add_argument("--warmup", type=int, default=20, help="untimed steps first")
    parser.add_argument("--min-seconds", type=float, default=1.0,
                        help="football_env: time each figure at least this long")  # fmt: skip
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--actors", nargs="+", choices=ACTORS, default=list(ACTORS))
    args = parser.parse_args(argv)
    if shutil.which("rcssserver") is None:
        print("rcssserver is not on PATH (see README: rcss_bridge)", file=sys.stderr)
        return 1
    torch.set_num_threads(1)
    torch.manual_seed(0)
    policy = Policy(NetworkConfig()).eval()
    rcss = SimulatorConfig(name="rcss")
    load_before = load()
    began = time.perf_counter()
    rows = []
    for size in args.sizes:
        for actor in args.actors:
            fe = measure(FOOTBALL_ENV, 1, size, actor, policy, steps=args.cycles,
                         warmup=args.warmup, min_seconds=args.min_seconds)  # fmt: skip
            fe_batch = measure(FOOTBALL_ENV, BATCH, size, actor, policy, steps=args.cycles // 4,
                               warmup=args.warmup, min_seconds=args.min_seconds)  # fmt: skip
            server = measure(rcss, 1, size, actor, policy, steps=args.cycles, warmup=args.warmup)
            rows.append((size, actor, fe, server, fe_batch))
            print(f"  {size}v{size} {actor}: football_env {fe:,.0f}, rcss {server:,.0f}, "
                  f"football_env B={BATCH} {fe_batch:,.0f} steps/s", file=sys.stderr)  # fmt: skip
    elapsed = time.perf_counter() - began
    print(table(rows))
    print()
    print(
        f"Wall clock throughout (the server is another process). {args.cycles} server cycles "
        f"per rcss figure, football_env at least {args.cycles} steps and {args.min_seconds:g} s; "
        f"policy: NetworkConfig() defaults, one forward per team per step, CPU, 1 torch "
        f"thread. Load average {load_before} before, {load()} after, on {os.cpu_count()} "
        f"cores ({platform.processor() or platform.machine()}); {elapsed:.0f} s in all."
    )
    return 0


def table(rows: list[tuple[int, str, float, float, float]]) -> str:
    """The Markdown table: one row per (team size, actor)."""
    lines = [
        "| players | actions | football_env, 1 game (steps/s) | rcssserver bridge, 1 game "
        f"(steps/s) | football_env / bridge | paper's ratio | football_env, {BATCH} games "
        "(game steps/s) |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for size, actor, fe, server, fe_batch in rows:
        paper = f"{PAPER_RATIO[actor]:.0f}×" if size == 11 else "—"
        lines.append(
            f"| {size}v{size} | {actor} | {fe:,.0f} | {server:,.0f} | {fe / server:.1f}× | "
            f"{paper} | {fe_batch:,.0f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
