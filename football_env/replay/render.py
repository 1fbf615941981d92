"""Drawing games: `render_frame` (a frame), `match_frames` (a game's frames), `write_video`.

A frame looks like the paper's Fig. 1: a striped green pitch with white touch lines, end lines,
halfway line and centre circle; the goal mouths (|y| <= goal_width / 2) drawn as goals beyond
the end lines; each player a circle of radius 1 in its team's colour (home blue, away red) with
its legs (a bar through the centre perpendicular to the heading, `leg_length` to each side) and a
short yellow facing line along the heading; the ball a white circle of radius 1; above the pitch
a header strip with the score and the step counter.

    frames = match_frames(params, home_team, away_team, seed=0)   # a generator of frames
    write_video(frames, "outputs/match.mp4", fps=20)               # or .gif
    write_video(render_recording(recording), "outputs/match.gif")  # a `MatchRecording`

A live state (`render_frame`) and a recording (`render_recording`) are drawn by the same
`draw_frame`, from one game's arrays.

Screen convention: world x grows to the right and world y grows *up* (the image row axis is
flipped), so the home team (attacking +x) plays left to right and a player with heading pi/2
faces the top of the frame. `world_to_pixel` is the exact mapping.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

import imageio_ffmpeg
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from football_env.params import AWAY, HOME, TEAM_NAMES, EnvParams
from football_env.replay.recording import MatchRecording, TeamPolicy, play_states
from football_env.state import EnvState

RGB = tuple[int, int, int]

HOME_COLOUR: RGB = (40, 110, 235)
AWAY_COLOUR: RGB = (225, 45, 45)
TEAM_COLOURS: tuple[RGB, RGB] = (HOME_COLOUR, AWAY_COLOUR)
FACING_COLOUR: RGB = (255, 215, 0)
BALL_COLOUR: RGB = (255, 255, 255)
OUTLINE_COLOUR: RGB = (15, 15, 15)
GRASS_COLOUR: RGB = (46, 139, 62)
STRIPE_COLOUR: RGB = (54, 152, 70)
SURROUND_COLOUR: RGB = (30, 104, 45)
LINE_COLOUR: RGB = (245, 245, 245)
NET_COLOUR: RGB = (190, 196, 190)
HEADER_COLOUR: RGB = (24, 24, 28)
TEXT_COLOUR: RGB = (235, 235, 235)

MARGIN = 5.0  # pitch units of surround drawn around the pitch
GOAL_DEPTH = 2.5  # pitch units the goals reach beyond the end lines
HEADER_UNITS = 4.0  # height of the header strip, in pitch units
CENTRE_CIRCLE_RADIUS = 9.15
STRIPE_LENGTH = 10.0  # pitch units per grass stripe along x
FACING_FROM, FACING_TO = 0.4, 2.0  # the facing line, in pitch units from the centre
LEG_WIDTH = 0.6  # pitch units
LINE_WIDTH = 0.25  # pitch units
VIDEO_FORMATS = (".mp4", ".gif")


def frame_size(params: EnvParams, *, scale: float = 8.0) -> tuple[int, int]:
    """(height, width) in pixels of `render_frame`'s frames; both even (video codecs need it)."""
    width = (params.pitch_length + 2 * MARGIN) * scale
    height = (params.pitch_width + 2 * MARGIN + HEADER_UNITS) * scale
    return 2 * int(np.ceil(height / 2)), 2 * int(np.ceil(width / 2))


def world_to_pixel(points: np.ndarray, *, params: EnvParams, scale: float = 8.0) -> np.ndarray:
    """Pixel coordinates (column, row) [..., 2] of world points [..., 2]; world y is flipped.

    At scale 8 with the 100 x 70 pitch: (0, 0) -> ((50 + 5) * 8, (4 + 35 + 5) * 8) =
    (440, 352); (-50, 35), the top-left corner of the pitch -> (40, 72).
    """
    points = np.asarray(points, dtype=np.float64)
    col = (points[..., 0] + params.half_length + MARGIN) * scale
    row = (HEADER_UNITS + MARGIN + params.half_width - points[..., 1]) * scale
    return np.stack([col, row], axis=-1)


def render_frame(
    state: EnvState,
    params: EnvParams,
    game: int = 0,
    *,
    scale: float = 8.0,
    team_names: tuple[str, str] = TEAM_NAMES,
) -> np.ndarray:
    """Game `game` of `state` as an RGB uint8 frame [H, W, 3] (H, W from `frame_size`).

    The world y axis points up on screen (image rows are flipped; see `world_to_pixel`). The
    header reads "<home name> 2 - 1 <away name>" (names in team colours) and "step t/T".
    """
    if not 0 <= game < state.num_games:
        raise IndexError(f"game {game} is outside the batch of {state.num_games} games")
    return draw_frame(
        params,
        pos=state.pos[game],
        heading=state.heading[game],
        ball_pos=state.ball_pos[game],
        score=(int(state.score[game, HOME]), int(state.score[game, AWAY])),
        t=int(state.t[game]),
        scale=scale,
        team_names=team_names,
    )


def draw_frame(
    params: EnvParams,
    *,
    pos: np.ndarray,
    heading: np.ndarray,
    ball_pos: np.ndarray,
    score: tuple[int, int],
    t: int,
    scale: float = 8.0,
    team_names: tuple[str, str] = TEAM_NAMES,
) -> np.ndarray:
    """One game's frame [H, W, 3] uint8 from its arrays: `pos` [P, 2], `heading` [P],
    `ball_pos` [2], the score (home, away) and the step `t`."""
    if scale <= 0:
        raise ValueError(f"scale must be positive, got {scale}")
    image = _pitch(params, scale).copy()
    draw = ImageDraw.Draw(image)
    pos, heading = np.asarray(pos, dtype=np.float64), np.asarray(heading, dtype=np.float64)
    _draw_players(draw, pos, heading, params, scale)
    _draw_disc(
        draw, np.asarray(ball_pos, dtype=np.float64), params.radius, BALL_COLOUR, params, scale
    )
    _draw_header(
        draw,
        width=image.width,
        height=round(HEADER_UNITS * scale),
        score=score,
        t=t,
        episode_length=params.episode_length,
        team_names=team_names,
    )
    return np.asarray(image, dtype=np.uint8).copy()


def render_recording(
    recording: MatchRecording, *, scale: float = 8.0, team_names: tuple[str, str] | None = None
) -> Iterator[np.ndarray]:
    """The frames [H, W, 3] of a recording, one per recorded frame (T + 1), lazily.

    The header names are the recording's team names unless `team_names` is given.
    """
    names = recording.team_names if team_names is None else team_names
    for k in range(recording.num_steps + 1):
        home, away = recording.score[k]
        yield draw_frame(
            recording.params,
            pos=recording.pos[k],
            heading=recording.heading[k],
            ball_pos=recording.ball_pos[k],
            score=(int(home), int(away)),
            t=recording.start_step + k,
            scale=scale,
            team_names=names,
        )


def match_frames(
    params: EnvParams,
    home: TeamPolicy,
    away: TeamPolicy,
    *,
    seed: int,
    steps: int | None = None,
    scale: float = 8.0,
    team_names: tuple[str, str] = TEAM_NAMES,
) -> Iterator[np.ndarray]:
    """Play one game and yield its frames [H, W, 3]: the kick-off, then one per step.

    The game is game 0 of `core.reset(params, num_games, seed)`, so with deterministic teams it
    replays game 0 of a batch started from the same seed. `steps` (default: the whole episode,
    `params.episode_length`) must lie in 1..episode_length; `steps + 1` frames come out. The
    game is played lazily as frames are consumed (`list(...)` keeps them all; one 11v11 frame
    at scale 8 is 1.8 MB). `recording.record_match` keeps the game instead.
    """
    for state in play_states(params, home, away, seed=seed, steps=steps):
        yield render_frame(state, params, scale=scale, team_names=team_names)


def write_video(
    frames: Sequence[np.ndarray] | Iterable[np.ndarray], path: str | Path, *, fps: float = 20
) -> int:
    """Write RGB uint8 frames [H, W, 3] to `path` as MP4 (H.264, yuv420p) or GIF, by extension.

    Parent folders are created. Frames of odd height or width are padded by one edge pixel
    (H.264 with yuv420p needs even sizes). Returns the number of frames written.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_FORMATS:
        raise ValueError(
            f"cannot write video {str(path)!r}: unknown extension {path.suffix!r}, "
            f"use one of {', '.join(VIDEO_FORMATS)}"
        )
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    checked = _checked_frames(frames)
    first = next(checked, None)
    if first is None:
        raise ValueError("write_video got no frames")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        return _write_gif(first, checked, path, fps=fps)
    return _write_mp4(first, checked, path, fps=fps)


def _checked_frames(frames: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
    shape: tuple[int, ...] | None = None
    for index, frame in enumerate(frames):
        arr = np.asarray(frame)
        if arr.dtype != np.uint8 or arr.ndim != 3 or arr.shape[2] != 3:
            raise ValueError(
                f"frame {index} must be RGB uint8 [H, W, 3], got {arr.dtype} {arr.shape}"
            )
        if shape is None:
            shape = arr.shape
        elif arr.shape != shape:
            raise ValueError(f"frame {index} has shape {arr.shape}, frame 0 has {shape}")
        yield arr


def _write_mp4(first: np.ndarray, rest: Iterator[np.ndarray], path: Path, *, fps: float) -> int:
    h, w = first.shape[:2]
    pad = ((0, h % 2), (0, w % 2), (0, 0))
    writer = imageio_ffmpeg.write_frames(
        str(path),
        (w + w % 2, h + h % 2),
        fps=fps,
        codec="libx264",
        pix_fmt_out="yuv420p",
        macro_block_size=1,
        ffmpeg_log_level="error",
    )
    writer.send(None)  # start ffmpeg
    count = 0
    try:
        for frame in _chain(first, rest):
            writer.send(np.ascontiguousarray(np.pad(frame, pad, mode="edge")))
            count += 1
    finally:
        writer.close()
    return count


def _write_gif(first: np.ndarray, rest: Iterator[np.ndarray], path: Path, *, fps: float) -> int:
    # One palette, taken from the first frame, for every frame: no flicker, and fast.
    palette = Image.fromarray(first).quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    images = [
        Image.fromarray(frame).quantize(palette=palette, dither=Image.Dither.NONE)
        for frame in _chain(first, rest)
    ]
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=round(1000 / fps),
        loop=0,
        optimize=False,
    )
    return len(images)


def _chain(first: np.ndarray, rest: Iterator[np.ndarray]) -> Iterator[np.ndarray]:
    yield first
    yield from rest


@functools.lru_cache(maxsize=16)
def _pitch(params: EnvParams, scale: float) -> Image.Image:
    """The static part of the frame: surround, striped grass, lines and goals."""
    height, width = frame_size(params, scale=scale)
    image = Image.new("RGB", (width, height), SURROUND_COLOUR)
    draw = ImageDraw.Draw(image)
    hl, hw = params.half_length, params.half_width
    line = max(1, round(LINE_WIDTH * scale))

    def box(x0: float, y0: float, x1: float, y1: float) -> list[float]:
        (c0, r0), (c1, r1) = world_to_pixel(
            np.array([(x0, y1), (x1, y0)]), params=params, scale=scale
        )
        return [c0, r0, c1, r1]

    draw.rectangle(box(-hl, -hw, hl, hw), fill=GRASS_COLOUR)
    for k, x0 in enumerate(np.arange(-hl, hl, STRIPE_LENGTH)):
        if k % 2:
            draw.rectangle(box(x0, -hw, min(x0 + STRIPE_LENGTH, hl), hw), fill=STRIPE_COLOUR)
    half_goal = params.goal_width / 2
    for side in (-1.0, 1.0):
        x_line, x_back = side * hl, side * (hl + GOAL_DEPTH)
        goal = box(min(x_line, x_back), -half_goal, max(x_line, x_back), half_goal)
        draw.rectangle(goal, fill=NET_COLOUR, outline=LINE_COLOUR, width=line)
    draw.rectangle(box(-hl, -hw, hl, hw), outline=LINE_COLOUR, width=line)
    draw.line(box(0.0, -hw, 0.0, hw), fill=LINE_COLOUR, width=line)
    r = CENTRE_CIRCLE_RADIUS
    draw.ellipse(box(-r, -r, r, r), outline=LINE_COLOUR, width=line)
    draw.ellipse(box(-0.4, -0.4, 0.4, 0.4), fill=LINE_COLOUR)
    draw.rectangle([0, 0, width, round(HEADER_UNITS * scale) - 1], fill=HEADER_COLOUR)
    return image


def _draw_players(
    draw: ImageDraw.ImageDraw,
    pos: np.ndarray,
    heading: np.ndarray,
    params: EnvParams,
    scale: float,
) -> None:
    # pos [P, 2], heading [P]
    forward = np.stack([np.cos(heading), np.sin(heading)], axis=-1)  # [P, 2]
    left = np.stack([-forward[:, 1], forward[:, 0]], axis=-1)  # [P, 2], perpendicular
    legs = world_to_pixel(
        np.stack([pos - params.leg_length * left, pos + params.leg_length * left], axis=1),
        params=params,
        scale=scale,
    )  # [P, 2 ends, 2]
    facing = world_to_pixel(
        np.stack([pos + FACING_FROM * forward, pos + FACING_TO * forward], axis=1),
        params=params,
        scale=scale,
    )  # [P, 2 ends, 2]
    colours = [TEAM_COLOURS[HOME]] * params.team_sizes[HOME]
    colours += [TEAM_COLOURS[AWAY]] * params.team_sizes[AWAY]
    leg_width = max(1, round(LEG_WIDTH * scale))
    for p in range(params.num_players):
        draw.line(legs[p].ravel().tolist(), fill=colours[p], width=leg_width)
    for p in range(params.num_players):
        _draw_disc(draw, pos[p], params.radius, colours[p], params, scale)
    facing_width = max(1, round(LINE_WIDTH * scale))
    for p in range(params.num_players):
        draw.line(facing[p].ravel().tolist(), fill=FACING_COLOUR, width=facing_width)


def _draw_disc(
    draw: ImageDraw.ImageDraw,
    centre: np.ndarray,
    radius: float,
    colour: RGB,
    params: EnvParams,
    scale: float,
) -> None:
    col, row = world_to_pixel(centre, params=params, scale=scale)
    r = radius * scale
    draw.ellipse([col - r, row - r, col + r, row + r], fill=colour, outline=OUTLINE_COLOUR)


@functools.lru_cache(maxsize=8)
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def _draw_header(
    draw: ImageDraw.ImageDraw,
    *,
    width: int,
    height: int,
    score: tuple[int, int],
    t: int,
    episode_length: int,
    team_names: tuple[str, str],
) -> None:
    font = _font(max(8, round(height * 0.6)))
    parts = [
        (team_names[HOME], TEAM_COLOURS[HOME]),
        (f" {score[HOME]} - {score[AWAY]} ", TEXT_COLOUR),
        (team_names[AWAY], TEAM_COLOURS[AWAY]),
    ]
    x = (width - sum(font.getlength(text) for text, _ in parts)) / 2
    for text, colour in parts:
        draw.text((x, height / 2), text, fill=colour, font=font, anchor="lm")
        x += font.getlength(text)
    step_text = f"step {t}/{episode_length}"
    draw.text((width - height / 2, height / 2), step_text, fill=TEXT_COLOUR, font=font, anchor="rm")


__all__ = [
    "AWAY_COLOUR",
    "BALL_COLOUR",
    "HOME_COLOUR",
    "TEAM_COLOURS",
    "VIDEO_FORMATS",
    "TeamPolicy",
    "draw_frame",
    "frame_size",
    "match_frames",
    "render_frame",
    "render_recording",
    "world_to_pixel",
    "write_video",
]
