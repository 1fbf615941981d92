"""The same pairs of teams on football_env (the paper's physics and `physics="rcss"`) and on
the RoboCup 2D server, in one run: how far each simulator's result is from the server's.

    python benchmarks/rcss_gap.py                                   # 2v2, 200 / 40 games
    python benchmarks/rcss_gap.py --games 500 --server-games 200 --team zoo:2v2

Each pairing plays `--games` games on football_env and `--server-games` on rcssserver 19
(on PATH, or `--binary`), half of them with the sides swapped, players spawned anywhere in
their own half (`spawn=random`), shaping off, episodes of 400 steps or cycles; on the server
`simple` actions and `see` vision, `--servers` servers at a time. `rcss_naive`, the server's
own naive team, plays on the server only. For the command's motion errors cycle by cycle,
see `python -m rcss_bridge.gap`.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import torch

from football_env import EnvParams
from mappo.config.simulator import FOOTBALL_ENV, SimulatorConfig
from mappo.evaluation.games import EvalResult, evaluate
from mappo.loop.checkpoint import load_policy
from mappo.networks.policy import Policy
from mappo.zoo import resolve

Team = Policy | str


def both_sides(team: Team, opponent: Team, *, games: int, **kw: object) -> EvalResult:
    """`team` against `opponent` over `games` games, half of them as the away side."""
    home = evaluate(team, opponent, games=games - games // 2, **kw)  # type: ignore[arg-type]
    away = evaluate(opponent, team, games=games // 2, seed=1, **kw)  # type: ignore[arg-type]
    n = home.games + away.games
    wins, losses = home.wins + away.losses, home.losses + away.wins
    score = (wins + 0.5 * (n - wins - losses)) / n
    outcomes = [1.0] * wins + [0.0] * losses + [0.5] * (n - wins - losses)
    var = sum((o - score) ** 2 for o in outcomes) / max(n - 1, 1)
    return EvalResult(
        games=n, wins=wins, draws=n - wins - losses, losses=losses, score=score,
        score_stderr=(var / n) ** 0.5,
        goals_for=(home.goals_for * home.games + away.goals_against * away.games) / n,
        goals_against=(home.goals_against * home.games + away.goals_for * away.games) / n,
        voided=home.voided + away.voided,
    )  # fmt: skip


def cell(result: EvalResult | None) -> str:
    if result is None:
        return "—"
    return (f"{result.score:.3f} ± {result.score_stderr:.3f} "
            f"({result.goals_for:.2f}–{result.goals_against:.2f})")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--team-size", type=int, default=2)
    parser.add_argument("--games", type=int, default=200, help="per pairing on football_env")
    parser.add_argument("--server-games", type=int, default=40, help="per pairing on the server")
    parser.add_argument("--servers", type=int, default=10, help="servers at a time")
    parser.add_argument("--team", default="zoo:2v2", help="the trained team (a checkpoint)")
    parser.add_argument("--binary", help="the rcssserver to run (default: on PATH)")
    args = parser.parse_args()
    if shutil.which(args.binary or "rcssserver") is None:
        sys.exit("rcss_gap: no rcssserver on PATH (give --binary)")
    torch.set_num_threads(1)
    n = args.team_size
    trained = load_policy(resolve(args.team)).policy
    pairs: list[tuple[str, Team, str, Team]] = [
        ("naive", "naive", "random", "random"),
        ("teamwork", "teamwork", "naive", "naive"),
        (args.team, trained, "naive", "naive"),
        ("rcss_naive", "rcss_naive", "naive", "naive"),
        (args.team, trained, "rcss_naive", "rcss_naive"),
    ]
    sims = {
        "football_env": (EnvParams.for_team_size(n, spawn="random"), FOOTBALL_ENV, args.games),
        'football_env, `physics="rcss"`': (EnvParams.rcss(n, spawn="random"), FOOTBALL_ENV,
                                           args.games),
        "rcssserver 19": (EnvParams.for_team_size(n, spawn="random"),
                          SimulatorConfig(name="rcss", binary=args.binary,
                                          eval_servers=args.servers), args.server_games),
    }  # fmt: skip
    print(f"{n}v{n}; mean outcome of the first team ± s.e. (goals per game for–against)\n")
    print("| pairing | " + " | ".join(sims) + " |")
    print("|---|" + "---:|" * len(sims))
    started = time.perf_counter()
    for a_label, a, b_label, b in pairs:
        cells = []
        for params, simulator, games in sims.values():
            server_only = "rcss_naive" in (a_label, b_label)
            if server_only and not simulator.on_server:
                cells.append(None)
                continue
            cells.append(both_sides(a, b, games=games, params=params, simulator=simulator))
        print(f"| {a_label} vs {b_label} | " + " | ".join(cell(c) for c in cells) + " |",
              flush=True)  # fmt: skip
    print(f"\n{time.perf_counter() - started:.0f} s; football_env {args.games} games per pairing, "
          f"the server {args.server_games}")  # fmt: skip


if __name__ == "__main__":
    main()
