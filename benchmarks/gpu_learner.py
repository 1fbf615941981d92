"""The learner on CUDA against the CPU, and what it means for an 11v11 run on a GPU box.

    python benchmarks/gpu_learner.py                  # on a machine with a CUDA device
    python benchmarks/gpu_learner.py --quick          # fewer repeats, smaller fragments
    python benchmarks/gpu_learner.py --devices cpu    # the CPU rows alone (any machine)

Rows, for the laptop and the paper-size networks at 2v2 and 11v11 (`learner_throughput.py`
measures each: a `RolloutWorker` collects real football_env fragments in self-play, then
`Learner.update` trains on them, 5 epochs x 8 minibatches of 25-step chunks):

- learned agent-steps/s on each device, and CUDA's ratio to the CPU (the CPU with
  `--cpu-threads` torch threads);
- batched team inference, players/s of one `Policy.act` for all players of `--games`
  games, on each device;
- collected agent-steps/s of one CPU rollout worker (one thread, as a Ray worker runs).

Then the projection: with `--workers` CPU workers feeding one CUDA learner, the system runs
at min(learner rate, workers x worker rate), and the hours for `--budget` agent-steps
follow. Only torch, numpy, numba and the project's env and learner are imported (plus
gymnasium, which the env's spaces use): a GPU box without Ray, Hydra or wandb runs it.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import torch
from learner_throughput import NETWORKS, collect_rate, measure

from football_env.observation import OBS_KEYS
from football_env.params import HOME, EnvParams
from football_env.vector_env import VectorFootballEnv
from mappo.networks.policy import Policy


def inference_rate(network: str, team_size: int, games: int, device: str, repeats: int) -> float:
    """Players/s of one batched `Policy.act` for one team of `games` games on `device`."""
    env = VectorFootballEnv(games, EnvParams.for_team_size(team_size), seed=0)
    out = env.reset(seed=0)
    m = games * team_size
    obs = {
        k: torch.from_numpy(out.obs[HOME][k].reshape(m, *out.obs[HOME][k].shape[2:])).to(device)
        for k in OBS_KEYS
    }
    policy = Policy(NETWORKS[network]).to(device).eval()
    state = policy.initial_state(m)
    for _ in range(3):  # warm-up
        policy.act(obs, state)
    times = []
    for _ in range(repeats):
        if device == "cuda":
            torch.cuda.synchronize()
        begin = time.perf_counter()
        for _ in range(20):
            _, _, state = policy.act(obs, state)
        if device == "cuda":
            torch.cuda.synchronize()
        times.append((time.perf_counter() - begin) / 20)
    return m / statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--devices", nargs="+", default=["cpu", "cuda"])
    parser.add_argument("--team-sizes", type=int, nargs="+", default=[2, 11])
    parser.add_argument(
        "--networks", nargs="+", choices=sorted(NETWORKS), default=["laptop", "paper"]
    )
    parser.add_argument("--cpu-threads", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--games", type=int, default=32, help="games per fragment")
    parser.add_argument("--fragment", type=int, default=100, help="steps per fragment")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=15, help="CPU workers of the projection")
    parser.add_argument("--budget", type=float, default=1e9, help="agent-steps to project")
    parser.add_argument("--quick", action="store_true", help="1 repeat, 16 games x 50 steps")
    args = parser.parse_args()
    if args.quick:
        args.repeats, args.games, args.fragment = 1, 16, 50
    if "cuda" in args.devices and not torch.cuda.is_available():
        raise SystemExit("gpu_learner: torch sees no CUDA device; use --devices cpu")
    gpu = torch.cuda.get_device_name() if torch.cuda.is_available() else "no CUDA device"
    print(f"torch {torch.__version__}, {gpu}, {os.cpu_count()} cores, numpy {np.__version__}\n")
    lines = [
        "| team | network | device | learned steps/s | vs CPU | inference players/s | "
        "worker steps/s (1 thread) |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    projections = []
    for team_size in args.team_sizes:
        for network in args.networks:
            learned: dict[str, float] = {}
            worker_rate = float("nan")
            for device in args.devices:
                torch.set_num_threads(args.cpu_threads if device == "cpu" else 1)
                row = measure(
                    team_size,
                    network,
                    games=args.games,
                    fragment=args.fragment,
                    repeats=args.repeats,
                    device=device,
                )
                learned[device] = row.learned
                if device == "cpu":
                    torch.set_num_threads(1)  # a rollout worker's setting
                    worker_rate = collect_rate(
                        team_size, network, games=args.games, fragment=args.fragment
                    )
                speed = inference_rate(network, team_size, args.games, device, args.repeats)
                ratio = learned[device] / learned["cpu"] if "cpu" in learned else float("nan")
                lines.append(
                    f"| {team_size}v{team_size} | {network} | {device} | {row.learned:,.0f} "
                    f"| {ratio:.1f}x | {speed:,.0f} | {worker_rate:,.0f} |"
                )
                print(lines[-1], flush=True)
            best = max(learned.values())
            system = min(best, args.workers * worker_rate)
            projections.append(
                f"- {team_size}v{team_size}, {network}: {args.workers} workers x "
                f"{worker_rate:,.0f} = {args.workers * worker_rate:,.0f} collected/s, the "
                f"learner {best:,.0f}/s: {args.budget:,.0f} agent-steps in "
                f"{args.budget / system / 3600:.1f} h"
            )
    print("\n" + "\n".join(lines))
    print(f"\nProjection ({args.games} games x {args.fragment} steps per fragment):")
    print("\n".join(projections))


if __name__ == "__main__":
    main()
