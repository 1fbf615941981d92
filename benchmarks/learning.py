"""Learning curves on this machine: score vs random and naive against wall time.

    python benchmarks/learning.py --team-size 1 --minutes 5 --opponent bot:random
    python benchmarks/learning.py --team-size 2 --minutes 30 --opponent league

Trains with the local runner (one process), evaluating every `--eval-every` seconds of
training over `--eval-games` games against `random` and `naive`, and prints one Markdown row
per evaluation plus when the score vs random first reached 0.9. Evaluation time is not
counted as training time.

Opponents: `bot:<name>` (a fixed handcrafted team), `self_play`, `polyak`, or `league` (past
snapshots plus the random and naive teams as fixed members, sampled with p ∝ w^ψ).
"""

from __future__ import annotations

import argparse
import time

import torch

from football_env import EnvParams
from league import FixedConfig, LeagueConfig, PolyakConfig, SchemeConfig, SelfPlayConfig
from mappo.config import NetworkConfig, PPOConfig
from mappo.evaluation import evaluate
from mappo.runner import LocalRunner, RunConfig


def scheme(name: str) -> SchemeConfig:
    if name.startswith("bot:"):
        return FixedConfig(team=name.removeprefix("bot:"))
    if name == "self_play":
        return SelfPlayConfig()
    if name == "polyak":
        return PolyakConfig()
    if name == "league":
        return LeagueConfig(handcrafted=("random", "naive"), include_latest=True, min_games=20)
    raise SystemExit(f"unknown opponent {name!r}: bot:<team>, self_play, polyak or league")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--team-size", type=int, default=1)
    parser.add_argument("--minutes", type=float, default=5.0, help="training wall time")
    parser.add_argument("--opponent", default="bot:random")
    parser.add_argument("--eval-every", type=float, default=60.0, help="seconds of training")
    parser.add_argument("--eval-games", type=int, default=200)
    parser.add_argument("--games", type=int, default=32, help="games per fragment")
    parser.add_argument("--fragment", type=int, default=100, help="steps per fragment")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)

    params = EnvParams.for_team_size(args.team_size)
    runner = LocalRunner(
        env_params=params,
        opponent=scheme(args.opponent),
        network=NetworkConfig(hidden_size=64, embed_size=32, num_heads=2, lstm_size=64),
        ppo=PPOConfig(lr=1e-3, num_minibatches=8, entropy_coef=0.0),
        run=RunConfig(
            games_per_worker=args.games,
            fragment_length=args.fragment,
            eval_every=0,
            checkpoint_every=0,
        ),
        seed=args.seed,
        device="cpu",
    )
    policy = runner.workers[0].policy

    def row(trained: float) -> tuple[float, float]:
        policy.load_state_dict(runner.learner.weights())
        scores = [
            evaluate(policy, bot, games=args.eval_games, params=params, seed=1234).score
            for bot in ("random", "naive")
        ]
        print(
            f"| {trained / 60:6.1f} | {runner.learner.version:5d} | "
            f"{runner.learner.agent_steps:,} | {scores[0]:.3f} | {scores[1]:.3f} | "
            f"{'on' if runner.learner.shaping else 'off'} |",
            flush=True,
        )
        return scores[0], scores[1]

    print(f"### {args.team_size}v{args.team_size}, opponent {args.opponent}, seed {args.seed}\n")
    print("| minutes | updates | agent-steps | vs random | vs naive | shaping |")
    print("|---:|---:|---:|---:|---:|---|")
    trained, reached = 0.0, None
    row(trained)
    next_eval = args.eval_every
    while trained < args.minutes * 60:
        begin = time.perf_counter()
        runner.iterate()
        trained += time.perf_counter() - begin
        if trained >= next_eval or trained >= args.minutes * 60:
            vs_random, _ = row(trained)
            next_eval += args.eval_every
            if reached is None and vs_random >= 0.9:
                reached = trained
    print()
    if reached is None:
        print("The score vs random did not reach 0.9.")
    else:
        print(f"Score vs random first >= 0.9 after {reached / 60:.1f} minutes of training.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
