"""Forward + backward of the networks' layers: `nn.Linear` against `mappo.networks.linear.Linear`.

    python benchmarks/linear_backward.py                 # laptop and paper layer sizes, 1 thread
    python benchmarks/linear_backward.py --threads 2

The rows are layers of one minibatch of the laptop presets (8 minibatches of a 100-step
fragment; laptop_2v2: 128 games, laptop_11v11: 48 games): in the policy, the opponents'
encoder (a row per opponent of every player; the teammates' is the same with one row fewer),
the own-state encoder and a hidden layer; in the critic, the players' and own-state encoders
(a row per player of every game-step). Each is timed as `y = layer(x); y.backward(g)` (median
of `--repeats`), the weight and bias gradients always, the input's where the layer is not the
first. Only torch and the project's layer are imported.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import torch
from torch import nn

from football_env.params import F_BALL, F_ENTITY, F_GLOBAL_BALL, F_GLOBAL_ENTITY, F_SELF
from mappo.networks.linear import Linear

# (team size, games per update) of the laptop presets; a policy minibatch is 1/8 of an update
PRESETS = {2: 128, 11: 48}
NETWORKS = {"laptop": (64, 32), "paper": (128, 64)}  # (hidden, embed)


def layer_shapes(team_size: int, hidden: int, embed: int) -> list[tuple[str, int, int, int, bool]]:
    """(name, rows, in, out, input needs grad) of one policy and one critic minibatch."""
    game_steps = PRESETS[team_size] * 100 // 8  # per minibatch
    players = game_steps * team_size  # agent-steps per minibatch
    return [
        ("policy opponents layer 1", players * team_size, F_ENTITY, hidden, False),
        ("policy opponents layer 2", players * team_size, hidden, embed, True),
        ("policy own layer 1", players, F_SELF + F_BALL, hidden, False),
        ("policy hidden layer", players, hidden, hidden, True),
        ("critic players layer 1", players, F_GLOBAL_ENTITY, hidden, False),
        ("critic own layer 1", players, F_GLOBAL_BALL + F_GLOBAL_ENTITY, hidden, False),
    ]


def seconds(layer: nn.Linear, x: torch.Tensor, grad: torch.Tensor, repeats: int) -> float:
    times = []
    for _ in range(repeats + 1):  # the first is a warm-up
        layer.zero_grad(set_to_none=True)
        begin = time.perf_counter()
        layer(x).backward(grad)
        times.append(time.perf_counter() - begin)
    return statistics.median(times[1:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print("| team | network | layer | rows x in -> out | nn.Linear ms | Linear ms | speed-up |")
    print("|---|---|---|---|---:|---:|---:|")
    for team_size in PRESETS:
        for network, (hidden, embed) in NETWORKS.items():
            for name, rows, size_in, size_out, input_grad in layer_shapes(team_size, hidden, embed):
                ours = Linear(size_in, size_out)
                reference = nn.Linear(size_in, size_out)
                x = torch.randn(rows, size_in, requires_grad=input_grad)
                grad = torch.randn(rows, size_out)
                base = seconds(reference, x, grad, args.repeats)
                fast = seconds(ours, x, grad, args.repeats)
                print(
                    f"| {team_size}v{team_size} | {network} | {name} | {rows:,} x {size_in} -> "
                    f"{size_out} | {1e3 * base:.2f} | {1e3 * fast:.2f} | {base / fast:.2f}x |",
                    flush=True,
                )
    print(
        f"\ntorch {torch.__version__}, {args.threads} thread(s), {os.cpu_count()} cores, "
        f"load {os.getloadavg()[0]:.1f}"
    )


if __name__ == "__main__":
    main()
