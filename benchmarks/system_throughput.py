"""Throughput of the Ray system: agent-steps/s collected and learned, learner busy fraction
and policy lag, for several worker counts and team sizes.

    python benchmarks/system_throughput.py                       # 2v2 and 11v11, 1/2/10 workers
    python benchmarks/system_throughput.py --seconds 30 --network tiny --team-sizes 2
    python benchmarks/system_throughput.py --team-sizes 11 --workers 2 --fragment 400 \
        --opponent polyak --seconds 1800 --timeline store.csv   # paper_polyak's store, 30 min

Each row is one `RayRunner` on an embedded local cluster with this machine's CPUs (its
split of them among learner and workers is shown): one warm-up iteration (actor start-up,
first fragments), then iterations until `--seconds` of wall time have passed; the last
update may run past that. Rates are over that measured window:

- collected: agent-steps of every fragment that reached the driver, used or not;
- learned: agent-steps of the fragments the learner updated on;
- busy: the learner's time inside `update` (fetching its fragments included) / wall time;
- lag: the learner's mean policy lag per update, and the largest lag of any used fragment;
- dropped: fragments discarded for exceeding `max_policy_lag`, as a share of those arrived;
- bytes/step: the learned fragments' array bytes per agent-step (`Trajectory.nbytes`);
- store: Ray's object store in shared memory, sampled every `--store-every` seconds in the
  window (first / largest / last sample, MiB), and spilled: MiB written to disk in the
  window. `--timeline` writes every sample (seconds, updates, MiB, objects, spilled MiB).

Agent-steps count the learning team's players only (`Trajectory.agent_steps`).
"""

from __future__ import annotations

import argparse
import csv
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import ray

from football_env.params import EnvParams
from league import PolyakConfig, SelfPlayConfig
from mappo.config.learning import NetworkConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.distributed import POLICY_LAG_MAX, RayRunner, RaySystemConfig
from mappo.distributed.session import object_store_usage
from mappo.logs import metrics as M

NETWORKS = {
    "paper": NetworkConfig(),  # the defaults: hidden 128, embed 64, 4 heads, LSTM 128
    "tiny": NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16),
}
OPPONENTS = {"self_play": SelfPlayConfig(), "polyak": PolyakConfig()}
MIB = 1024 * 1024


class StoreSampler:
    """A thread that reads the object store every `every` seconds while a row is measured;
    `samples` holds (seconds since start, updates, used MiB, objects, spilled MiB)."""

    def __init__(self, every: float, updates: Callable[[], int]) -> None:
        self.every, self.updates = every, updates
        self.samples: list[tuple[float, int, float, int, float]] = []
        self._stop = threading.Event()
        self._begin = time.perf_counter()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def __enter__(self) -> StoreSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.sample()  # the state at the end of the window

    def sample(self) -> None:
        usage = object_store_usage()
        if usage is None:
            raise RuntimeError("Ray's object store cannot be read here; see the warning above")
        self.samples.append(
            (
                time.perf_counter() - self._begin,
                self.updates(),
                usage.used_bytes / MIB,
                usage.objects,
                usage.spilled_bytes / MIB,
            )
        )

    def _loop(self) -> None:
        while True:
            self.sample()
            if self._stop.wait(self.every):
                return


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
    bytes_per_step: float  # of the learned fragments
    store_mib: tuple[float, float, float]  # first, largest, last sample in the window
    spilled_mib: float  # spilled to disk in the window


def measure(
    *,
    team_size: int,
    workers: int,
    network: NetworkConfig,
    rollout: RolloutConfig,
    batch_fragments: int,
    max_policy_lag: int,
    seconds: float,
    opponent: SelfPlayConfig | PolyakConfig,
    store_every: float,
    timeline: list[tuple[float, int, float, int, float]],
) -> Row:
    load = os.getloadavg()[0]
    system = RaySystemConfig(batch_fragments=batch_fragments, max_policy_lag=max_policy_lag)
    spec = ExperimentSpec(
        env=EnvParams.for_team_size(team_size),
        network=network,
        opponent=opponent,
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
        history: list[dict[str, float]] = []
        with StoreSampler(store_every, lambda: len(history)) as store:
            while time.perf_counter() - begin < seconds:
                history.append(runner.iterate())
        wall = time.perf_counter() - begin
        timeline.extend(store.samples)
        used = [sample[2] for sample in store.samples]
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
            bytes_per_step=float(np.mean([m[M.FRAGMENT_BYTES_PER_STEP] for m in history])),
            store_mib=(used[0], max(used), used[-1]),
            spilled_mib=store.samples[-1][4] - store.samples[0][4],
        )
    finally:
        runner.close()


def table(rows: list[Row]) -> str:
    lines = [
        "| team | workers | CPUs/worker | iters | wall s | collected steps/s | "
        "learned steps/s | learner busy | lag mean / max | dropped | bytes/step | "
        "store MiB first / max / last | spilled MiB | load |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        first, largest, last = r.store_mib
        lines.append(
            f"| {r.team_size}v{r.team_size} | {r.workers} | {r.worker_cpus:g} | {r.iterations} "
            f"| {r.seconds:.0f} | {r.collected:,.0f} | {r.learned:,.0f} | {100 * r.busy:.0f}% "
            f"| {r.lag_mean:.1f} / {r.lag_max:.0f} | {100 * r.dropped:.0f}% "
            f"| {r.bytes_per_step:,.0f} | {first:,.0f} / {largest:,.0f} / {last:,.0f} "
            f"| {r.spilled_mib:,.0f} | {r.load:.1f} |"
        )
    return "\n".join(lines)


def write_timeline(
    path: str, team_size: int, workers: int, samples: list[tuple[float, int, float, int, float]]
) -> None:
    """Append one row's samples to the CSV at `path` (header when the file is new)."""
    new = not os.path.exists(path)
    with open(path, "a", newline="") as file:
        out = csv.writer(file)
        if new:
            out.writerow(["team", "workers", "seconds", "updates", "mib", "objects", "spilled_mib"])
        team = f"{team_size}v{team_size}"
        for seconds, updates, mib, objects, spilled in samples:
            row = [team, workers, f"{seconds:.1f}", updates, f"{mib:.1f}", objects]
            out.writerow([*row, f"{spilled:.1f}"])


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
    parser.add_argument("--opponent", choices=sorted(OPPONENTS), default="self_play")
    parser.add_argument(
        "--store-every", type=float, default=5.0, help="seconds between object-store samples"
    )
    parser.add_argument("--timeline", help="CSV file for every object-store sample")
    args = parser.parse_args()
    if args.store_every <= 0:
        parser.error(f"--store-every must be positive, got {args.store_every}")

    rollout = RolloutConfig(games_per_worker=args.games, fragment_length=args.fragment)
    ray.init(address="local", num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
    rows = []
    timeline: list[tuple[float, int, float, int, float]] = []
    try:
        for team_size in args.team_sizes:
            for workers in args.workers:
                start = len(timeline)
                rows.append(
                    measure(
                        team_size=team_size,
                        workers=workers,
                        network=NETWORKS[args.network],
                        rollout=rollout,
                        batch_fragments=args.batch_fragments,
                        max_policy_lag=args.max_policy_lag,
                        seconds=args.seconds,
                        opponent=OPPONENTS[args.opponent],
                        store_every=args.store_every,
                        timeline=timeline,
                    )
                )
                if args.timeline:
                    write_timeline(args.timeline, team_size, workers, timeline[start:])
                print(table(rows[-1:]).splitlines()[-1], flush=True)
    finally:
        ray.shutdown()
    print(
        f"\n{args.network} network, {args.games} games x {args.fragment} steps per fragment, "
        f"{args.batch_fragments} fragments per update, max policy lag {args.max_policy_lag}, "
        f"opponent {args.opponent}, Ray with {args.num_cpus} CPUs on {os.cpu_count()} cores\n"
    )
    print(table(rows))


if __name__ == "__main__":
    main()
