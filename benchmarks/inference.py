"""Policy inference and learner throughput at 11v11, printed as Markdown tables.

    python benchmarks/inference.py            # full run (about two CPU-minutes on one core)
    python benchmarks/inference.py --quick    # shorter timings, a smaller learner batch

Inference (the default `NetworkConfig`, `torch.set_num_threads(1)`, real 11v11 observations
from `VectorFootballEnv` after random play, cycled over a pool of steps), in players per
second of one team's decisions, best of `--repeats` rounds of `--seconds` per case (the
cases take turns within a round, so that load from other processes hits them alike). Time is
the process's CPU time by default (`--clock cpu`): with one thread it equals the wall time
of an idle core and does not count time lost to other processes; `--clock wall` times the
wall clock.

1. per-agent: one `Policy.act` call per player (M = 1), looped over the 11 players of a
   team, each with its own LSTM state (tensors prepared beforehand: network cost only);
2. per team: one `Policy.act` call for the 11 players of one game (M = 11, same tensors);
3. per team over B games: one `PolicyPlayer.act` call for all players of B games
   (M = 11·B), the rollout worker's path from numpy observations `[B, 11, ...]`, so the
   conversion and reshapes are included.

Learner: agent-steps per second through `Learner.update` (default `PPOConfig`: 5 epochs)
on one fragment of 8 games x 11 players x 400 steps with recurrent chunks of 25, collected by
a `RolloutWorker` in self-play; on the CPU, and on CUDA when `torch.cuda.is_available()`.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np
import torch

from football_env.observation import OBS_KEYS, Observation
from football_env.params import HOME, EnvParams
from football_env.vector_env import VectorFootballEnv
from mappo.algorithm.learner import Learner
from mappo.algorithm.players import PolicyPlayer
from mappo.algorithm.rollout import RolloutWorker
from mappo.algorithm.trajectory import Trajectory
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig
from mappo.networks import LSTMState, Policy

TEAM_SIZE = 11
GAME_COUNTS = (1, 8, 32)
POOL_STEPS = 16  # distinct observation steps cycled through while timing
PAPER_CLAIM = "up to 5x (batched team inference)"  # Smit et al. (2023)
TARGET = 20.0  # the speed-up this project aims for at B = 32
EPOCHS = PPOConfig().epochs  # passes over the batch in one update


@dataclass(frozen=True)
class Case:
    """One way of deciding a team's actions: `run(n)` makes n team-steps of decisions."""

    name: str
    rows: int  # M, players in one forward pass
    players: int  # players decided per team-step
    run: Callable[[int], None]
    paper: str = ""


Clock = Callable[[], float]
CLOCKS: dict[str, Clock] = {"cpu": time.process_time, "wall": time.perf_counter}


def calibrate(run: Callable[[int], None], seconds: float, clock: Clock) -> int:
    """A call count n for which `run(n)` lasts about `seconds` (after a warm-up)."""
    run(2)
    n = 1
    while True:
        start = clock()
        run(n)
        elapsed = clock() - start
        if elapsed > seconds / 4:
            return max(1, int(n * seconds / elapsed))
        n *= 4


def best_rates(cases: list[Case], seconds: float, repeats: int, clock: Clock) -> list[float]:
    """Best players/s of each case over `repeats` rounds; the cases take turns within each
    round, so load from other processes slows them alike."""
    counts = [calibrate(case.run, seconds, clock) for case in cases]
    best = [0.0] * len(cases)
    for _ in range(repeats):
        for i, (case, n) in enumerate(zip(cases, counts, strict=True)):
            start = clock()
            case.run(n)
            best[i] = max(best[i], n * case.players / (clock() - start))
    return best


def observation_pool(num_games: int, seed: int = 0) -> list[Observation]:
    """Home observations `[B, 11, ...]` of `POOL_STEPS` consecutive steps of random play."""
    params = EnvParams.for_team_size(TEAM_SIZE)
    env = VectorFootballEnv(num_games, params, seed=seed)
    rng = np.random.default_rng(seed)
    out = env.reset()
    for _ in range(20):  # leave the kick-off formation
        out = env.step(*rng.uniform(-1, 1, (2, num_games, TEAM_SIZE, 2)))
    pool = []
    for _ in range(POOL_STEPS):
        pool.append(out.obs[HOME])
        out = env.step(*rng.uniform(-1, 1, (2, num_games, TEAM_SIZE, 2)))
    return pool


def per_agent(policy: Policy, pool: list[Observation]) -> Callable[[int], None]:
    """(1) one `act` per player, M = 1, over the 11 players of game 0."""
    steps = [
        [
            {k: torch.from_numpy(obs[k][0, i : i + 1].copy()) for k in OBS_KEYS}
            for i in range(TEAM_SIZE)
        ]
        for obs in pool
    ]
    states: list[LSTMState] = [policy.initial_state(1) for _ in range(TEAM_SIZE)]

    def run(n: int) -> None:
        for s in range(n):
            players = steps[s % POOL_STEPS]
            for i in range(TEAM_SIZE):
                _, _, states[i] = policy.act(players[i], states[i])

    return run


def per_team(policy: Policy, pool: list[Observation]) -> Callable[[int], None]:
    """(2) one `act` for the team of game 0, M = 11."""
    steps = [{k: torch.from_numpy(obs[k][0].copy()) for k in OBS_KEYS} for obs in pool]
    state = policy.initial_state(TEAM_SIZE)

    def run(n: int) -> None:
        nonlocal state
        for s in range(n):
            _, _, state = policy.act(steps[s % POOL_STEPS], state)

    return run


def per_team_games(
    policy: Policy, pool: list[Observation], num_games: int
) -> Callable[[int], None]:
    """(3) one `PolicyPlayer.act` for the team in `num_games` games, M = 11·B."""
    steps = [{k: np.ascontiguousarray(obs[k][:num_games]) for k in OBS_KEYS} for obs in pool]
    player = PolicyPlayer(
        policy,
        num_games=num_games,
        team_size=TEAM_SIZE,
        generator=torch.Generator().manual_seed(0),
    )
    starts = np.zeros(num_games, dtype=bool)

    def run(n: int) -> None:
        for s in range(n):
            player.act(steps[s % POOL_STEPS], starts)

    return run


def learner_batch(num_games: int, steps: int, chunk: int) -> list[Trajectory]:
    """One self-play fragment of `num_games` 11v11 games, `steps` long."""
    rollout = RolloutConfig(games_per_worker=num_games, fragment_length=steps, chunk_length=chunk)
    spec = ExperimentSpec(env=EnvParams.for_team_size(TEAM_SIZE), rollout=rollout)
    worker = RolloutWorker(spec, index=0)
    worker.set_weights(Policy(NetworkConfig()).state_dict(), version=0)
    trajectories, _ = worker.collect()
    return trajectories


def learner_rate(trajectories: list[Trajectory], device: str, repeats: int, clock: Clock) -> float:
    """Agent-steps per second of `Learner.update` (best of `repeats`, after one warm-up);
    CUDA is timed by the wall clock whatever `clock` is (the GPU's time is not the process's)."""
    if device.startswith("cuda"):
        clock = time.perf_counter
    learner = Learner(ExperimentSpec(env=EnvParams.for_team_size(TEAM_SIZE)), device=device)
    learner.update(trajectories)
    steps = sum(t.agent_steps for t in trajectories)
    rates = []
    for _ in range(repeats):
        if device.startswith("cuda"):
            torch.cuda.synchronize()
        start = clock()
        learner.update(trajectories)
        if device.startswith("cuda"):
            torch.cuda.synchronize()
        rates.append(steps / (clock() - start))
    return max(rates)


def fmt(rate: float) -> str:
    return f"{rate:,.0f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs, smaller batch")
    parser.add_argument("--seconds", type=float, default=None, help="seconds per timing run")
    parser.add_argument("--repeats", type=int, default=5, help="timing rounds")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="cpu",
        help="cpu: the process's CPU time (robust on a shared machine, one thread); wall",
    )
    parser.add_argument("--learner-games", type=int, default=8)
    parser.add_argument("--learner-steps", type=int, default=None, help="default 400 (quick: 100)")
    parser.add_argument("--chunk", type=int, default=25)
    parser.add_argument("--learner-repeats", type=int, default=2, help="timed updates")
    args = parser.parse_args(argv)
    seconds = args.seconds or (0.3 if args.quick else 1.0)
    learner_steps = args.learner_steps or (100 if args.quick else 400)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)

    print(
        f"torch {torch.__version__}, {args.threads} thread(s), "
        f"{platform.processor() or platform.machine()}, default NetworkConfig, "
        f"{args.clock} clock\n"
    )
    policy = Policy(NetworkConfig()).eval()
    pool = observation_pool(max(GAME_COUNTS))
    cases = [
        Case("per agent: 11 `Policy.act` calls", 1, TEAM_SIZE, per_agent(policy, pool), "1x"),
        Case(
            "per team: one `Policy.act`, 1 game",
            TEAM_SIZE,
            TEAM_SIZE,
            per_team(policy, pool),
            PAPER_CLAIM,
        ),
    ]
    cases += [
        Case(
            f"per team over B games, B = {b}: one `PolicyPlayer.act`",
            TEAM_SIZE * b,
            TEAM_SIZE * b,
            per_team_games(policy, pool, b),
        )
        for b in GAME_COUNTS
    ]
    rates = best_rates(cases, seconds, args.repeats, CLOCKS[args.clock])
    baseline = rates[0]

    print("### Policy inference at 11v11: players per second (one team's decisions)\n")
    print("| forward passes | M (rows per forward) | players/s | speed-up over per agent | paper |")
    print("|---|---:|---:|---:|---|")
    for case, rate in zip(cases, rates, strict=True):
        print(
            f"| {case.name} | {case.rows} | {fmt(rate)} | {rate / baseline:.1f}x | {case.paper} |"
        )
    speedup = rates[-1] / baseline
    verdict = "met" if speedup >= TARGET else "NOT met"
    print(f"\nTarget >= {TARGET:.0f}x at B = {GAME_COUNTS[-1]}: {speedup:.1f}x ({verdict}).")

    trajectories = learner_batch(args.learner_games, learner_steps, args.chunk)
    steps = sum(t.agent_steps for t in trajectories)
    print(
        f"\n### Learner: `Learner.update` agent-steps/s ({args.learner_games} games x "
        f"{TEAM_SIZE} players x {learner_steps} steps = {steps:,} agent-steps, chunks of "
        f"{args.chunk}, {EPOCHS} epochs)\n"
    )
    print("| device | agent-steps/s | agent-step-epochs/s |\n|---|---:|---:|")
    cpu = learner_rate(trajectories, "cpu", args.learner_repeats, CLOCKS[args.clock])
    print(f"| cpu ({args.threads} thread(s)) | {fmt(cpu)} | {fmt(EPOCHS * cpu)} |")
    if torch.cuda.is_available():
        cuda = learner_rate(trajectories, "cuda", args.learner_repeats + 1, time.perf_counter)
        print(f"| cuda ({torch.cuda.get_device_name()}) | {fmt(cuda)} | {fmt(EPOCHS * cuda)} |")
    else:
        print("| cuda | skipped: torch.cuda.is_available() is False | |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
