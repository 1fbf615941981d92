"""Where an update's time goes: the learner and the rollout worker measured apart, per team
size and network, on this machine (no Ray).

    python benchmarks/learner_throughput.py                          # 1v1, 2v2, 11v11 x both
    python benchmarks/learner_throughput.py --team-sizes 2 --networks laptop --threads 2
    python benchmarks/learner_throughput.py --device cuda            # the learner on a GPU
    python benchmarks/learner_throughput.py --epochs 5 --plain-linear   # as before issue 13

Per row: one `RolloutWorker` plays `--games` games of self-play for `--fragment` steps
(the laptop presets' 32 x 100), then `Learner.update` trains on that fragment (the PPO
settings of the laptop presets: `--epochs` (2, laptop_2v2's; the paper's 5), 8 minibatches,
25-step chunks). `--plain-linear` makes every layer `nn.Linear`'s `F.linear` (the networks
before `mappo.networks.linear`). After a warm-up
fragment and update (numba and torch warm up), `--repeats` of each are timed:

- collected: agent-steps per second of `collect` (the learning team's players, inference
  for both teams and the env included);
- learned: agent-steps per second of `update` (all epochs; fragment-to-tensor copy
  included), the median and the fastest repeat;
- learner share: learn / (collect + learn) of a sequential local runner's wall time.

Times are wall clock (`time.perf_counter`) with the CPU time of this process beside it: on
a shared machine the CPU-time figure is the steadier one. Only torch, numpy, numba and
the project's env and learner are imported (a GPU box without Ray, Hydra or wandb runs it).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import torch

from football_env.params import EnvParams
from mappo.algorithm.learner import Learner
from mappo.algorithm.rollout import RolloutWorker
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig
from mappo.networks import linear
from mappo.networks.policy import Policy

NETWORKS = {
    "laptop": NetworkConfig(hidden_size=64, embed_size=32, num_heads=2, lstm_size=64),
    "paper": NetworkConfig(),  # hidden 128, embed 64, 4 heads, LSTM 128
}
LAPTOP_PPO = PPOConfig(lr=1e-3, num_minibatches=8, entropy_coef=0.0)  # the laptop presets'


@dataclass(frozen=True)
class Row:
    team_size: int
    network: str
    device: str
    agent_steps: int  # per fragment and update
    collect_s: float  # median wall seconds of one fragment
    learn_s: float  # median wall seconds of one update
    learn_best_s: float
    learn_cpu_s: float  # median CPU seconds of this process per update

    @property
    def collected(self) -> float:
        return self.agent_steps / self.collect_s

    @property
    def learned(self) -> float:
        return self.agent_steps / self.learn_s

    @property
    def share(self) -> float:
        return self.learn_s / (self.learn_s + self.collect_s)


def self_play_spec(
    team_size: int, network: str, *, games: int, fragment: int, ppo: PPOConfig = LAPTOP_PPO
) -> ExperimentSpec:
    """Self-play of `games` games and `fragment`-step fragments in 25-step chunks, seed 0."""
    return ExperimentSpec(
        env=EnvParams.for_team_size(team_size),
        network=NETWORKS[network],
        ppo=ppo,
        rollout=RolloutConfig(games_per_worker=games, fragment_length=fragment, chunk_length=25),
    )


def timed(fn: Callable[[], object]) -> tuple[float, float]:
    """(wall seconds, CPU seconds of this process) of `fn()`, CUDA work included."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    if torch.cuda.is_available():
        torch.cuda.synchronize()
    return time.perf_counter() - wall, time.process_time() - cpu


def measure(
    team_size: int,
    network: str,
    *,
    games: int,
    fragment: int,
    repeats: int,
    device: str,
    ppo: PPOConfig = LAPTOP_PPO,
) -> Row:
    spec = self_play_spec(team_size, network, games=games, fragment=fragment, ppo=ppo)
    worker = RolloutWorker(spec, index=0)
    learner = Learner(spec, device=device)
    worker.set_weights(learner.weights(), learner.version)
    fragment_, _ = worker.collect()  # warm-up: numba compiles, torch allocates
    learner.update(fragment_)
    collects, learns = [], []
    for _ in range(repeats):
        wall = time.perf_counter()
        fragment_, _ = worker.collect()
        collects.append(time.perf_counter() - wall)
        learns.append(timed(lambda batch=fragment_: learner.update(batch)))
        worker.set_weights(learner.weights(), learner.version)
    return Row(
        team_size=team_size,
        network=network,
        device=device,
        agent_steps=fragment_[0].agent_steps,
        collect_s=statistics.median(collects),
        learn_s=statistics.median(w for w, _ in learns),
        learn_best_s=min(w for w, _ in learns),
        learn_cpu_s=statistics.median(c for _, c in learns),
    )


def collect_rate(team_size: int, network: str, *, games: int, fragment: int) -> float:
    """Agent-steps/s of one `RolloutWorker` fragment of self-play after a warm-up one."""
    worker = RolloutWorker(self_play_spec(team_size, network, games=games, fragment=fragment), 0)
    worker.set_weights(Policy(NETWORKS[network]).state_dict(), 0)
    worker.collect()
    begin = time.perf_counter()
    trajectories, _ = worker.collect()
    return trajectories[0].agent_steps / (time.perf_counter() - begin)


def table(rows: list[Row]) -> str:
    lines = [
        "| team | network | device | agent-steps | collected steps/s | learned steps/s "
        "(median / best) | learn CPU s | learner share |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r.team_size}v{r.team_size} | {r.network} | {r.device} | {r.agent_steps:,} "
            f"| {r.collected:,.0f} | {r.learned:,.0f} / {r.agent_steps / r.learn_best_s:,.0f} "
            f"| {r.learn_cpu_s:.2f} | {100 * r.share:.0f}% |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--team-sizes", type=int, nargs="+", default=[1, 2, 11])
    parser.add_argument(
        "--networks", nargs="+", choices=sorted(NETWORKS), default=["laptop", "paper"]
    )
    parser.add_argument("--games", type=int, default=32, help="games per fragment")
    parser.add_argument("--fragment", type=int, default=100, help="steps per fragment")
    parser.add_argument("--repeats", type=int, default=5, help="timed fragments and updates")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--device", default="cpu", help="the learner's device")
    parser.add_argument("--epochs", type=int, default=2, help="PPO epochs per update")
    parser.add_argument(
        "--plain-linear", action="store_true", help="every layer through F.linear (as before)"
    )
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.plain_linear:
        linear.NARROW_INPUT = 0  # no layer takes the tall weight-gradient product
    ppo = replace(LAPTOP_PPO, epochs=args.epochs)
    rows = []
    for team_size in args.team_sizes:
        for network in args.networks:
            rows.append(
                measure(
                    team_size,
                    network,
                    games=args.games,
                    fragment=args.fragment,
                    repeats=args.repeats,
                    device=args.device,
                    ppo=ppo,
                )
            )
            print(table(rows[-1:]).splitlines()[-1], flush=True)
    layers = "nn.Linear" if args.plain_linear else "Linear"
    print(
        f"\n{args.games} games x {args.fragment} steps per fragment, self-play, {args.epochs} "
        f"epochs x 8 minibatches, {layers} layers; torch {torch.__version__}, "
        f"{args.threads} thread(s), {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}\n"
    )
    print(table(rows))


if __name__ == "__main__":
    main()
