"""Throughput of football_env on one core, printed as Markdown tables.

    python benchmarks/env_throughput.py            # full tables (about two minutes)
    python benchmarks/env_throughput.py --quick    # fewer sizes, shorter runs

What is timed, per configuration (best of `--repeats` runs of `--seconds` each):
- batched core: `VectorFootballEnv(copy=False).step` — physics, auto-reset, rewards and all
  players' egocentric observations plus both critics' global states — with random actions
  drawn from a pre-generated pool; then the same with the server's physics
  (`EnvParams.rcss`, noise on) beside the paper's;
- the PettingZoo adapter on one game, random actions from a pre-generated pool, beside the
  batched core's B = 1 rate (the same game without per-agent dicts);
- naive vs teamwork (both handcrafted teams deciding every step), batched.
Compile time is measured separately in fresh processes (cold cache, then warm cache).

The clock is this process's CPU time by default (`--clock cpu`): everything timed runs on one
thread, so on a quiet machine it equals wall time, and on a shared one it is not inflated by
waiting for the core. `--clock wall` times wall-clock seconds.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from football_env import AWAY, HOME, EnvParams
from football_env.parallel_env import FootballParallelEnv
from football_env.vector_env import VectorFootballEnv

# Peers, measured on this machine by the project (random actions, one game), and the paper.
PEERS = [
    ("Google Research Football, 22 controlled players", "72", "-"),
    ("dm_control soccer", "13", "-"),
    ("VMAS football", "12", "-"),
    ("rcssserver 19 (real server)", "358", "2,400"),
    ("robosoc2d (C++, full-state obs only)", "15,000", "188,000"),
    ("paper's env (i7-8700K)", "1,533", "4,670"),
]


CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}
clock = CLOCKS["cpu"]


def best_rate(run_steps, units_per_call: float, seconds: float, repeats: int) -> float:
    """Best of `repeats` of (units per second) for `run_steps(n)` calls."""
    run_steps(3)  # warm up: compile / caches
    n = 1
    while True:  # calibrate a call count that lasts about `seconds`
        start = clock()
        run_steps(n)
        elapsed = clock() - start
        if elapsed > seconds / 4:
            break
        n *= 4
    n = max(1, int(n * seconds / elapsed))
    rates = []
    for _ in range(repeats):
        start = clock()
        run_steps(n)
        rates.append(n * units_per_call / (clock() - start))
    return max(rates)


def batched_rate(
    team_size: int, num_games: int, seconds: float, repeats: int, physics: str = "paper"
) -> float:
    make = EnvParams.rcss if physics == "rcss" else EnvParams.for_team_size
    params = make(team_size)
    env = VectorFootballEnv(num_games, params, seed=0, copy=False)
    env.reset()
    pool = np.random.default_rng(0).uniform(-1, 1, (16, 2, num_games, team_size, 2))

    def run(n: int) -> None:
        for i in range(n):
            env.step(pool[i % 16, 0], pool[i % 16, 1])

    return best_rate(run, num_games, seconds, repeats)


def pettingzoo_rate(team_size: int, seconds: float, repeats: int) -> float:
    env = FootballParallelEnv(team_size=team_size)
    env.reset(seed=0)
    pool = np.random.default_rng(0).uniform(-1, 1, (64, 2 * team_size, 2)).astype(np.float32)
    action_dicts = [dict(zip(env.possible_agents, a, strict=True)) for a in pool]

    def run(n: int) -> None:
        for i in range(n):
            env.step(action_dicts[i % 64])
            if not env.agents:
                env.reset()

    return best_rate(run, 1, seconds, repeats)


def bots_rate(num_games: int, seconds: float, repeats: int) -> float:
    from football_env.teams import make_team

    params = EnvParams.for_team_size(11)
    env = VectorFootballEnv(num_games, params, seed=0, copy=False)
    home = make_team("naive", params, HOME, seed=0)
    away = make_team("teamwork", params, AWAY, seed=1)
    out = env.reset()

    def run(n: int) -> None:
        nonlocal out
        for _ in range(n):
            out = env.step(home.act(out.obs[HOME]), away.act(out.obs[AWAY]))

    return best_rate(run, num_games, seconds, repeats)


COMPILE_SNIPPET = """
import time
t0 = time.perf_counter()
import numpy as np
from football_env import EnvParams
from football_env.vector_env import VectorFootballEnv
env = VectorFootballEnv(2, EnvParams.for_team_size(2), seed=0)
env.step(np.zeros((2, 2, 2)), np.zeros((2, 2, 2)))
print(time.perf_counter() - t0)
"""


def compile_times() -> tuple[float, float]:
    """Seconds to import and take the first step: with an empty kernel cache, then cached."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        times = [
            float(
                subprocess.run(
                    [sys.executable, "-c", COMPILE_SNIPPET],
                    env=env,
                    check=True,
                    capture_output=True,
                    text=True,
                ).stdout.split()[-1]
            )
            for _ in range(2)
        ]
    return times[0], times[1]


def fmt(rate: float) -> str:
    return f"{rate:,.0f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer sizes, shorter runs")
    parser.add_argument("--seconds", type=float, default=None, help="seconds per run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="cpu")
    args = parser.parse_args(argv)
    global clock
    clock = CLOCKS[args.clock]
    seconds = args.seconds or (0.3 if args.quick else 1.0)
    team_sizes = [1, 11] if args.quick else [1, 2, 5, 11]
    batches = [1, 256] if args.quick else [1, 64, 256, 1024]

    print(f"Clock: {args.clock} time, best of {args.repeats} runs of {seconds} s.\n")
    print("### Batched core: game-steps/s (one core; all players' observations included)\n")
    print("| players per side | " + " | ".join(f"B = {b}" for b in batches) + " |")
    print("|---|" + "---:|" * len(batches))
    one_game = {}  # the batched core's rate at B = 1 (batches[0]), for the PettingZoo table
    for n in team_sizes:
        rates = [batched_rate(n, b, seconds, args.repeats) for b in batches]
        one_game[n] = rates[0]
        print(f"| {n} | " + " | ".join(fmt(r) for r in rates) + " |")

    print("\n### The server's physics (`physics=\"rcss\"`) against the paper's, B = 256\n")
    print("| players per side | paper | rcss | rcss / paper |\n|---|---:|---:|---:|")
    for n in team_sizes:
        paper, rcss = (batched_rate(n, 256, seconds, args.repeats, p) for p in ("paper", "rcss"))
        print(f"| {n} | {fmt(paper)} | {fmt(rcss)} | {rcss / paper:.2f} |")

    print("\n### PettingZoo adapter, one game: steps/s, beside the batched core's B = 1\n")
    print("| players per side | PettingZoo | batched, B = 1 |\n|---|---:|---:|")
    for n in team_sizes:
        print(f"| {n} | {fmt(pettingzoo_rate(n, seconds, args.repeats))} | {fmt(one_game[n])} |")

    print("\n### Handcrafted teams deciding every step (naive vs teamwork, 11v11)\n")
    print("| games in the batch | game-steps/s |\n|---|---:|")
    for b in [1, 256]:
        print(f"| {b} | {fmt(bots_rate(b, seconds, args.repeats))} |")

    cold, warm = compile_times()
    print(f"\nImport + first step: {cold:.1f} s with an empty kernel cache, {warm:.1f} s cached.")

    print("\n### Peers (random actions, one game): steps/s\n")
    print("| simulator | 11v11 | 1v1 |\n|---|---:|---:|")
    for name, eleven, one in PEERS:
        print(f"| {name} | {eleven} | {one} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
