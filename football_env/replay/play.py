"""Play handcrafted teams against each other: a batch of games, a result table, a video, a replay.

    python -m football_env.replay.play --home naive --away teamwork --team-size 11 --games 20 \\
        --seed 0 --video outputs/match.mp4 --html outputs/match.html --record outputs/match.npz

All `--games` games run at once in one `VectorFootballEnv` for one episode. The table gives the
home team's wins, draws and losses, its average outcome (win 1, draw 0.5, loss 0) with the
standard error of that mean, the goals per game of each side and the simulation speed in
game-steps per second (teams' decisions included). With `--video`, `--html` or `--record`,
the batch is played again and its game 0 recorded (`football_env.replay.recording`): the same game
as game 0 of the table. `--video` draws it as MP4 or GIF (by extension), `--html` writes the
replay viewer (`football_env.replay.viewer`: one self-contained page), `--record` the recording
itself (`.npz`; `python -m football_env.replay.viewer match.npz match.html` makes its page later).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from football_env.params import AWAY, HOME, MAX_TEAM_SIZE, EnvParams
from football_env.replay.recording import SUFFIX as RECORDING_SUFFIX
from football_env.replay.recording import MatchRecording, TeamPolicy, record_match
from football_env.replay.render import VIDEO_FORMATS, render_recording, write_video
from football_env.replay.viewer import HTML_SUFFIX, write_viewer
from football_env.results import MatchSummary, summarise
from football_env.teams import TEAM_REGISTRY, make_team
from football_env.vector_env import VectorFootballEnv

_KEY_WIDTH = 15  # width of the key column of the result table


def play_games(
    params: EnvParams, home: TeamPolicy, away: TeamPolicy, *, num_games: int, seed: int
) -> tuple[np.ndarray, float]:
    """Play one episode of `num_games` games at once; return final scores [G, 2] and seconds."""
    env = VectorFootballEnv(num_games, params, seed=seed, copy=False)
    out = env.reset(seed=seed)
    start = time.perf_counter()
    for _ in range(params.episode_length):
        out = env.step(home.act(out.obs[HOME]), away.act(out.obs[AWAY]))
    elapsed = time.perf_counter() - start
    if not out.done.all():
        raise RuntimeError("games did not end after episode_length steps")
    return out.final_score.copy(), elapsed


def format_table(
    summary: MatchSummary,
    *,
    names: tuple[str, str],
    params: EnvParams,
    seed: int,
    steps_per_second: float,
) -> str:
    """The result table printed by the CLI."""
    home, away = names
    n_home, n_away = params.team_sizes
    rows = [
        ("match", f"{home} (home, {n_home}) vs {away} (away, {n_away})"),
        ("games", f"{summary.games} x {params.episode_length} steps, seed {seed}"),
        ("home W/D/L", f"{summary.wins} / {summary.draws} / {summary.losses}"),
        (
            "home outcome",
            f"{summary.mean_outcome:.3f} ± {summary.outcome_stderr:.3f}"
            "  (mean ± s.e.; win 1, draw 0.5, loss 0)",
        ),
        ("home goals/game", f"{summary.home_goals_per_game:.2f}"),
        ("away goals/game", f"{summary.away_goals_per_game:.2f}"),
        ("game-steps/s", f"{steps_per_second:,.0f}"),
    ]
    return "\n".join(_row(key, value) for key, value in rows)


def _row(key: str, value: str) -> str:
    return f"{key:<{_KEY_WIDTH}}  {value}"


def _team_size(text: str) -> int:
    try:
        size = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"team size must be an integer, got {text!r}") from None
    if not 1 <= size <= MAX_TEAM_SIZE:
        raise argparse.ArgumentTypeError(f"team size must be in 1..{MAX_TEAM_SIZE}, got {size}")
    return size


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="football-play",
        description="Play handcrafted football teams against each other and report the results.",
    )
    names = list(TEAM_REGISTRY)
    parser.add_argument("--home", choices=names, default="naive", help="home team (left)")
    parser.add_argument("--away", choices=names, default="teamwork", help="away team (right)")
    parser.add_argument("--team-size", type=_team_size, default=11, help="players per side (1..11)")
    parser.add_argument("--home-size", type=_team_size, help="home players, overrides --team-size")
    parser.add_argument("--away-size", type=_team_size, help="away players, overrides --team-size")
    parser.add_argument("--games", type=_positive, default=20, help="games played at once")
    parser.add_argument("--steps", type=_positive, help="episode length (default 400)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--video", type=Path, help=f"write game 0 to this file ({' or '.join(VIDEO_FORMATS)})"
    )
    parser.add_argument(
        "--html", type=Path, help=f"write game 0's replay viewer to this file ({HTML_SUFFIX})"
    )
    parser.add_argument(
        "--record", type=Path, help=f"write game 0's recording to this file ({RECORDING_SUFFIX})"
    )
    parser.add_argument(
        "--fps", type=_positive, default=20, help="video (and 1x replay) frames per second"
    )
    parser.add_argument("--scale", type=float, default=8.0, help="video pixels per pitch unit")
    return parser


def _check_suffixes(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    wanted = (
        ("--video", args.video, VIDEO_FORMATS),
        ("--html", args.html, (HTML_SUFFIX,)),
        ("--record", args.record, (RECORDING_SUFFIX,)),
    )
    for flag, path, suffixes in wanted:
        if path is not None and path.suffix.lower() not in suffixes:
            choice = suffixes[0] if len(suffixes) == 1 else f"one of {', '.join(suffixes)}"
            parser.error(f"{flag} {path}: unknown extension {path.suffix!r}, use {choice}")


def write_outputs(recording: MatchRecording, args: argparse.Namespace) -> list[str]:
    """Write the files asked for by `--video`, `--html` and `--record`; their table rows."""
    rows = []
    if args.video is not None:
        frames = render_recording(recording, scale=args.scale)
        count = write_video(frames, args.video, fps=args.fps)
        rows.append(_row("video", f"{args.video} ({count} frames, game 0)"))
    if args.html is not None:
        write_viewer(recording, args.html, fps=args.fps)
        rows.append(_row("replay", f"{args.html} (game 0)"))
    if args.record is not None:
        recording.save(args.record)
        rows.append(_row("recording", f"{args.record} (game 0)"))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _check_suffixes(parser, args)
    if args.scale <= 0:
        parser.error(f"--scale must be positive, got {args.scale}")
    sizes = (args.home_size or args.team_size, args.away_size or args.team_size)
    params = EnvParams(team_sizes=sizes)
    if args.steps is not None:
        params = params.replace(episode_length=args.steps)
    names = (args.home, args.away)

    def teams() -> tuple[TeamPolicy, TeamPolicy]:
        home = make_team(args.home, params, HOME, seed=args.seed)
        away = make_team(args.away, params, AWAY, seed=args.seed + 1)
        return home, away

    final_score, seconds = play_games(params, *teams(), num_games=args.games, seed=args.seed)
    speed = args.games * params.episode_length / seconds
    summary = summarise(final_score)
    print(format_table(summary, names=names, params=params, seed=args.seed, steps_per_second=speed))
    if any(path is not None for path in (args.video, args.html, args.record)):
        recording = record_match(
            params, *teams(), seed=args.seed, num_games=args.games, team_names=names
        )
        for row in write_outputs(recording, args):
            print(row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
