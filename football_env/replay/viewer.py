"""A replay viewer: one self-contained HTML page per recorded match (no network needed).

    write_viewer(recording, "outputs/match.html")         # from a `MatchRecording`
    python -m football_env.replay.viewer match.npz match.html     # from a saved recording

The page draws the match like `football_env.replay.render` (the paper's Fig. 1: striped pitch,
players as discs in team colours with their legs, a yellow facing line and a shirt number,
the white ball, a header with the score and the step) on a canvas, from the match data
embedded in the page as JSON, with play / pause, a speed choice (0.25x to 4x; 1x is `fps`
frames per second), a scrub slider with the goals marked, step buttons and keys (space,
arrows, shift + arrows, up / down for speed, Home, End).

The URL hash picks what the page opens with: `#step=N` opens at frame N, paused (add
`&paused=0` to play from there); `#scale=S` fixes the canvas at S CSS pixels per pitch unit
(default: fit the window); `#speed=2` picks a speed; without `step` the match plays from the
kick-off (`#paused=1` holds it there). At scale S the
canvas maps world points exactly like `render.world_to_pixel(points, scale=S)`
(`canvas_pixel`), with the canvas's page position in its `data-left` and `data-top`.

The data holds positions and the ball in integer hundredths of a pitch unit and headings in
integer milliradians (`POSITION_SCALE`, `HEADING_SCALE`): about 160 kB for 11v11, 400 steps.
"""

from __future__ import annotations

import argparse
import html
import json
import sys
from pathlib import Path
from typing import Any, Final

import numpy as np

from football_env.params import AWAY, HOME, EnvParams
from football_env.replay import render
from football_env.replay.recording import SUFFIX, MatchRecording, RecordingError
from football_env.replay.viewer_assets import TEMPLATE

HTML_SUFFIX: Final = ".html"
DEFAULT_FPS: Final = 20  # frames per second at 1x, like `render.write_video`
POSITION_SCALE: Final = 100  # positions in the page: integer hundredths of a pitch unit
HEADING_SCALE: Final = 1000  # headings in the page: integer milliradians
NUMBER_COLOUR: render.RGB = (255, 255, 255)  # shirt numbers

# Element ids of the page (see `football_env.replay.viewer_assets`).
DATA_ID: Final = "match-data"
CANVAS_ID: Final = "pitch"
SCORE_ID: Final = "score"
STEP_ID: Final = "step"
HOME_NAME_ID: Final = "home-name"
AWAY_NAME_ID: Final = "away-name"

_TITLE_TOKEN, _DATA_TOKEN = "__TITLE__", "__MATCH_JSON__"


def canvas_pixel(points: np.ndarray, *, params: EnvParams, scale: float) -> np.ndarray:
    """Canvas pixel coordinates (column, row) [..., 2] of world points [..., 2] in the page
    opened with `#scale=<scale>`: the page's `toCanvas`, which is `render.world_to_pixel`."""
    return render.world_to_pixel(points, params=params, scale=scale)


def hex_colour(rgb: render.RGB) -> str:
    """(40, 110, 235) -> "#286eeb"."""
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def _fixed(values: np.ndarray, scale: int) -> list[int]:
    return [int(v) for v in np.rint(np.asarray(values, dtype=np.float64) * scale).ravel()]


def viewer_data(recording: MatchRecording, *, fps: float = DEFAULT_FPS) -> dict[str, Any]:
    """The match data embedded in the page (JSON-ready): drawing constants from
    `football_env.replay.render`, and the frames as flat integer arrays (frame-major):
    `pos` [(T+1) * P * 2], `heading` [(T+1) * P], `ball` [(T+1) * 2], `score` [(T+1) * 2]."""
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    params = recording.params
    return {
        "team_sizes": list(params.team_sizes),
        "team_names": list(recording.team_names),
        "episode_length": params.episode_length,
        "start_step": recording.start_step,
        "seed": recording.seed,
        "fps": fps,
        "frames": recording.num_steps + 1,
        "pitch": {
            "length": params.pitch_length,
            "width": params.pitch_width,
            "goal_width": params.goal_width,
            "radius": params.radius,
            "leg_length": params.leg_length,
        },
        "draw": {
            "margin": render.MARGIN,
            "goal_depth": render.GOAL_DEPTH,
            "header_units": render.HEADER_UNITS,
            "centre_circle_radius": render.CENTRE_CIRCLE_RADIUS,
            "stripe_length": render.STRIPE_LENGTH,
            "facing_from": render.FACING_FROM,
            "facing_to": render.FACING_TO,
            "leg_width": render.LEG_WIDTH,
            "line_width": render.LINE_WIDTH,
        },
        "colours": {
            "teams": [hex_colour(render.TEAM_COLOURS[HOME]), hex_colour(render.TEAM_COLOURS[AWAY])],
            "facing": hex_colour(render.FACING_COLOUR),
            "ball": hex_colour(render.BALL_COLOUR),
            "outline": hex_colour(render.OUTLINE_COLOUR),
            "grass": hex_colour(render.GRASS_COLOUR),
            "stripe": hex_colour(render.STRIPE_COLOUR),
            "surround": hex_colour(render.SURROUND_COLOUR),
            "line": hex_colour(render.LINE_COLOUR),
            "net": hex_colour(render.NET_COLOUR),
            "header": hex_colour(render.HEADER_COLOUR),
            "text": hex_colour(render.TEXT_COLOUR),
            "number": hex_colour(NUMBER_COLOUR),
        },
        "pos_scale": POSITION_SCALE,
        "heading_scale": HEADING_SCALE,
        "pos": _fixed(recording.pos, POSITION_SCALE),
        "heading": _fixed(recording.heading, HEADING_SCALE),
        "ball": _fixed(recording.ball_pos, POSITION_SCALE),
        "score": [int(v) for v in recording.score.ravel()],
        "goals": [[goal.frame, goal.team] for goal in recording.goals],
    }


def page_title(recording: MatchRecording) -> str:
    """ "naive 1 - 4 teamwork · replay": the names and the final score."""
    home, away = recording.team_names
    goals_home, goals_away = (int(v) for v in recording.score[-1])
    return f"{home} {goals_home} - {goals_away} {away} · replay"


def viewer_html(recording: MatchRecording, *, fps: float = DEFAULT_FPS) -> str:
    """The whole page as one string: the template with the title and the match data."""
    data = json.dumps(viewer_data(recording, fps=fps), separators=(",", ":"))
    # In a <script> element only "</script" or "<!--" could end the JSON early: escape every <.
    data = data.replace("<", "\\u003c")
    page = TEMPLATE.replace(_TITLE_TOKEN, html.escape(page_title(recording)))
    return page.replace(_DATA_TOKEN, data)


def write_viewer(recording: MatchRecording, path: str | Path, *, fps: float = DEFAULT_FPS) -> Path:
    """Write the replay page of `recording` to `path` (folders made); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(viewer_html(recording, fps=fps), encoding="utf-8")
    return path


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m football_env.replay.viewer",
        description="Write the HTML replay viewer of a saved match recording.",
    )
    parser.add_argument("recording", type=Path, help=f"a recording ({SUFFIX}) to replay")
    parser.add_argument(
        "out",
        type=Path,
        nargs="?",
        help=f"the page to write (default: the recording's name, {HTML_SUFFIX})",
    )
    parser.add_argument("--fps", type=float, default=DEFAULT_FPS, help="frames per second at 1x")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    out = args.out if args.out is not None else args.recording.with_suffix(HTML_SUFFIX)
    if out.suffix.lower() != HTML_SUFFIX:
        parser.error(f"{out}: unknown extension {out.suffix!r}, use {HTML_SUFFIX}")
    if args.fps <= 0:
        parser.error(f"--fps must be positive, got {args.fps}")
    try:
        recording = MatchRecording.load(args.recording)
    except (FileNotFoundError, RecordingError) as error:
        parser.error(str(error))
    write_viewer(recording, out, fps=args.fps)
    print(f"{out} ({recording.num_steps + 1} frames, {page_title(recording)})")
    return 0


__all__ = [
    "CANVAS_ID",
    "DEFAULT_FPS",
    "HTML_SUFFIX",
    "SCORE_ID",
    "STEP_ID",
    "canvas_pixel",
    "viewer_data",
    "viewer_html",
    "write_viewer",
]


if __name__ == "__main__":
    sys.exit(main())
