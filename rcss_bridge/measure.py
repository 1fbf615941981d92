"""Measure the bridge on a live rcssserver: env steps per second, and how far each player's
pose estimate (seen flags, dead reckoning between sees) is from the trainer's truth.

    python -m rcss_bridge.measure --team-size 2 --steps 400
    python -m rcss_bridge.measure --team-size 11 --steps 200 --players naive --mode simple

`--players random` samples each agent's action space; another football_env team (`naive`,
`teamwork`) plays both sides through the `simple` action mode. The pose errors are taken
after every step, over all players: position (metres) and body direction (degrees).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from football_env.observation import OBS_KEYS
from football_env.parallel_env import SCORE
from football_env.params import TEAM_NAMES, EnvParams
from football_env.teams import TEAM_REGISTRY, make_team
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.parallel import MISSED_CYCLES, RCSSParallelEnv
from rcss_bridge.perception.localisation import normalize_angle


def summary(values: list[float]) -> str:
    x = np.asarray(values)
    return (
        f"mean {x.mean():.3f} median {np.median(x):.3f} p95 {np.percentile(x, 95):.3f} "
        f"max {x.max():.3f}"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--team-size", type=int, default=2)
    parser.add_argument("--steps", type=int, default=400, help="episode length in cycles")
    parser.add_argument("--mode", choices=("simple", "hybrid"), default="simple")
    parser.add_argument("--vision", choices=("see", "cone"), default="see")
    parser.add_argument("--players", choices=TEAM_REGISTRY, default="random")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.players != "random" and args.mode != "simple":
        parser.error("football_env teams play the simple action mode")
    params = EnvParams.for_team_size(args.team_size, episode_length=args.steps)
    config = RcssEnvConfig(params=params, action_mode=args.mode, vision=args.vision)
    env = RCSSParallelEnv(config)
    teams = [make_team(args.players, params, t, seed=args.seed) for t in (0, 1)]
    names = [[a for a in env.possible_agents if a.startswith(prefix)] for prefix in TEAM_NAMES]
    try:
        begin = time.perf_counter()
        obs, _ = env.reset(seed=args.seed)
        started = time.perf_counter()
        game = env.game
        position: list[float] = []
        heading: list[float] = []
        steps, missed, score = 0, 0, (0, 0)
        env.action_space("home_0").seed(args.seed)
        while env.agents:
            if args.players == "random":
                actions = {agent: env.action_space(agent).sample() for agent in env.agents}
            else:
                actions = {}
                for team, agents in zip(teams, names, strict=True):
                    stacked = {k: np.stack([obs[a][k] for a in agents])[None] for k in OBS_KEYS}
                    actions.update(zip(agents, team.act(stacked)[0], strict=True))
            obs, _, _, _, infos = env.step(actions)
            steps += 1
            score = infos["home_0"][SCORE]
            missed += infos["home_0"][MISSED_CYCLES]
            truth = game.truth
            assert truth is not None
            for p, localiser in enumerate(game.players.localisers):
                pose = localiser.pose
                if pose is not None:
                    position.append(math.dist((pose.x, pose.y), truth.pos[p]))
                    heading.append(abs(normalize_angle(pose.body - truth.body[p])))
        elapsed = time.perf_counter() - started
    finally:
        env.close()
    n = args.team_size
    print(
        f"{n}v{n} {args.mode} {args.players} ({args.vision}): {steps} steps in {elapsed:.2f} s = "
        f"{steps / elapsed:.0f} env steps/s ({steps * 2 * n / elapsed:.0f} agent steps/s); "
        f"server start + connect + reset {started - begin:.2f} s; score {score}; "
        f"missed cycles {missed}"
    )
    print(f"position error (m):  {summary(position)}")
    print(f"heading error (deg): {summary(heading)}")


if __name__ == "__main__":
    main()
