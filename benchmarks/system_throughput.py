"""Throughput of the Ray system: agent-steps/s collected and learned, learner busy fraction
and policy lag, for several worker counts and team sizes.

    python benchmarks/system_throughput.py                       # 2v2 and 11v11, 1/2/10 workers
    python benchmarks/system_throughput.py --seconds 30 --network tiny --team-sizes 2

Each row is one `RayRunner` on an embedded local cluster with this machine's CPUs (its
split of them among learner and workers is shown): one warm-up iteration (actor start-up,
first fragments), then iterations until `--seconds` of wall time have passed; the last
update may run past that. Rates are over that measured window:

- collected: agent-steps of every fragment that reached the driver, used or not;
- learned: agent-steps of the fragments the learner updated on;
- busy: the learner's time inside `update` (fetching its fragments included) / wall time;
- lag: the learner's mean policy lag per update, and the largest lag of any used fragment;
- dropped: fragments discarded for exceeding `max_policy_lag`, as a share of those arrived.

Agent-steps count the learning team's players only (`Trajectory.agent_steps`).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass, replace

import numpy as np
import ray

from football_env.params import EnvParams
from league import SelfPlayConfig
from mappo import metrics as M
from mappo.config import NetworkConfig
from mappo.distributed import POLICY_LAG_MAX, RayRunner, RaySystemConfig
from mappo.spec import ExperimentSpec, RolloutConfig, RunConfig

NETWORKS = {
    "paper": NetworkConfig(),  # the defaults: hidden 128, embed 64, 4 heads, LSTM 128
    "tiny": NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16),
}


@dataclass(frozen=True)
class Row:
    team_size: int
    workers: int
    worker_cpus: float
    iterations: int
    seconds: float
    collected: float  # agent-steps/s
    learned: float  # agent-steps/s
    busy: float
    lag_mean: float
    lag_max: float
    dropped: float  # share of arrived fragments
    load: float  # 1-minute load average at the start


def measure(
    *,
    team_size: int,
    workers: int,
    network: NetworkConfig,
    rollout: RolloutConfig,
    batch_fragments: int,
    max_policy_lag: int,
    seconds: float,
) -> Row:
    load = os.getloadavg()[0]
    system = RaySystemConfig(batch_fragments=batch_fragments, max_policy_lag=max_policy_lag)
    spec = ExperimentSpec(
        env=EnvParams.for_team_size(team_size),
        network=network,
        opponent=SelfPlayConfig(),
        rollout=replace(rollout, num_workers=workers),
        run=RunConfig(eval_every=0, checkpoint_every=0),
    )
    runner = RayRunner(spec, system, device="cpu")
    pool = runner.pool
    assert pool is not None
    try:
        first = runner.iterate()  # warm-up: actors start, first fragments
        begin = time.perf_counter()
        collected, learned = pool.collected_agent_steps, first[M.AGENT_STEPS]
        busy, arrived, dropped = (
            runner.learner_seconds,
            pool.arrived_fragments,
            pool.dropped_fragments,
        )
        history = []
        while time.perf_counter() - begin < seconds:
            history.append(runner.iterate())
        wall = time.perf_counter() - begin
        return Row(
            team_size=team_size,
            workers=workers,
            worker_cpus=runner.worker_cpus,
            iterations=len(history),
            seconds=wall,
            collected=(pool.collected_agent_steps - collected) / wall,
            learned=(history[-1][M.AGENT_STEPS] - learned) / wall,
            busy=(runner.learner_seconds - busy) / wall,
            lag_mean=float(np.mean([m[M.POLICY_LAG] for m in history])),
            lag_max=max(m[POLICY_LAG_MAX] for m in history),
            dropped=(pool.dropped_fragments - dropped) / max(1, pool.arrived_fragments - arrived),
            load=load,
        )
    finally:
        runner.close()


def table(rows: list[Row]) -> str:
    lines = [
        "| team | workers | CPUs/worker | iters | wall s | collected steps/s | "
        "learned steps/s | learner busy | lag mean / max | dropped | load |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r.team_size}v{r.team_size} | {r.workers} | {r.worker_cpus:g} | {r.iterations} "
            f"| {r.seconds:.0f} | {r.collected:,.0f} | {r.learned:,.0f} | {100 * r.busy:.0f}% "
            f"| {r.lag_mean:.1f} / {r.lag_max:.0f} | {100 * r.dropped:.0f}% | {r.load:.1f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--team-sizes", type=int, nargs="+", default=[2, 11])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2, 10])
    parser.add_argument("--seconds", type=float, default=60.0, help="measured wall time per row")
    parser.add_argument("--network", choices=sorted(NETWORKS), default="paper")
    parser.add_argument("--games", type=int, default=16, help="games per worker")
    parser.add_argument("--fragment", type=int, default=100, help="fragment length (steps)")
    parser.add_argument("--batch-fragments", type=int, default=2, help="fragments per update")
    parser.add_argument("--max-policy-lag", type=int, default=4)
    parser.add_argument("--num-cpus", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()

    rollout = RolloutConfig(games_per_worker=args.games, fragment_length=args.fragment)
    ray.init(address="local", num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
    rows = []
    try:
        for team_size in args.team_sizes:
            for workers in args.workers:
                rows.append(
                    measure(
                        team_size=team_size,
                        workers=workers,
                        network=NETWORKS[args.network],
                        rollout=rollout,
                        batch_fragments=args.batch_fragments,
                        max_policy_lag=args.max_policy_lag,
                        seconds=args.seconds,
                    )
                )
                print(table(rows[-1:]).splitlines()[-1], flush=True)
    finally:
        ray.shutdown()
    print(
        f"\n{args.network} network, {args.games} games x {args.fragment} steps per fragment, "
        f"{args.batch_fragments} fragments per update, max policy lag {args.max_policy_lag}, "
        f"self-play, Ray with {args.num_cpus} CPUs on {os.cpu_count()} cores\n"
    )
    print(table(rows))


if __name__ == "__main__":
    main()
