"""Rendering: geometry of the frame, colours at known world points, header text, videos."""

from __future__ import annotations

import imageio.v2 as imageio
import numpy as np
import pytest

from football_env import core
from football_env.observation import Observation
from football_env.parallel_env import FootballParallelEnv
from football_env.params import EnvParams
from football_env.replay.recording import record_match
from football_env.replay.render import (
    AWAY_COLOUR,
    BALL_COLOUR,
    FACING_COLOUR,
    HOME_COLOUR,
    draw_frame,
    frame_size,
    match_frames,
    render_frame,
    render_recording,
    world_to_pixel,
    write_video,
)
from football_env.state import EnvState, make_state

PARAMS_1V1 = EnvParams.for_team_size(1)
HEADER_ROWS = 32  # HEADER_UNITS 4 * scale 8


def one_v_one(
    *,
    home: tuple[float, float] = (-25.0, 10.0),
    home_heading: float = 0.0,
    away: tuple[float, float] = (25.0, -10.0),
    ball: tuple[float, float] = (0.0, 25.0),
    score: tuple[int, int] = (0, 0),
    t: int = 0,
) -> EnvState:
    return make_state(
        PARAMS_1V1,
        pos=np.array([home, away]),
        heading=np.array([home_heading, np.pi]),
        ball_pos=np.array(ball),
        score=np.array(score),
        t=t,
    )


def pixel(frame: np.ndarray, world: np.ndarray | tuple[float, float]) -> tuple[int, ...]:
    col, row = np.rint(world_to_pixel(np.asarray(world), params=PARAMS_1V1)).astype(int)
    return tuple(int(v) for v in frame[row, col])


def test_world_to_pixel_worked_example() -> None:
    # Scale 8, margin 5, header 4 units: (0, 0) -> ((50 + 5) * 8, (4 + 5 + 35 - 0) * 8).
    # The top-left pitch corner (-50, 35) -> (5 * 8, (4 + 5) * 8); y up means row goes down.
    points = np.array([(0.0, 0.0), (-50.0, 35.0), (50.0, -35.0)])
    expected = np.array([(440.0, 352.0), (40.0, 72.0), (840.0, 632.0)])
    np.testing.assert_allclose(world_to_pixel(points, params=PARAMS_1V1), expected)


def test_frame_shape_and_dtype_at_11v11() -> None:
    params = EnvParams.for_team_size(11)
    frame = render_frame(core.reset(params, num_games=3, seed=0), params, game=2)
    # (70 + 2 * 5 + 4) * 8 = 672 rows, (100 + 2 * 5) * 8 = 880 columns.
    assert frame_size(params) == (672, 880)
    assert frame.shape == (672, 880, 3)
    assert frame.dtype == np.uint8


def test_frame_size_is_even_at_any_scale() -> None:
    # scale 3: (84 * 3, 110 * 3) = (252, 330); scale 2.9: (243.6, 319) rounded up to even.
    assert frame_size(PARAMS_1V1, scale=3.0) == (252, 330)
    assert frame_size(PARAMS_1V1, scale=2.9) == (244, 320)
    frame = render_frame(one_v_one(), PARAMS_1V1, scale=2.9)
    assert frame.shape == (244, 320, 3)


def test_players_and_ball_in_their_colours() -> None:
    frame = render_frame(one_v_one(), PARAMS_1V1)
    assert pixel(frame, (-25.0, 10.0)) == HOME_COLOUR
    assert pixel(frame, (25.0, -10.0)) == AWAY_COLOUR
    assert pixel(frame, (0.0, 25.0)) == BALL_COLOUR


def test_world_y_points_up_on_screen() -> None:
    # A player at y = +30 lies in the upper part of the frame, one at y = -30 in the lower.
    frame = render_frame(one_v_one(home=(-25.0, 30.0), away=(-25.0, -30.0)), PARAMS_1V1)
    pitch = frame[HEADER_ROWS:]  # the header writes the team names in their colours
    home_rows = np.flatnonzero((pitch == HOME_COLOUR).all(axis=-1).any(axis=1))
    away_rows = np.flatnonzero((pitch == AWAY_COLOUR).all(axis=-1).any(axis=1))
    # Pitch rows 0..639 (pixel rows 32..671); y = 30 is pitch row (5 + 35 - 30) * 8 = 80.
    assert home_rows.max() < pitch.shape[0] // 2 < away_rows.min()
    assert 70 <= home_rows.mean() <= 90


@pytest.mark.parametrize("heading", [0.0, 0.7, np.pi / 2, -2.0])
def test_legs_are_perpendicular_to_the_heading(heading: float) -> None:
    centre = np.array([-25.0, 10.0])
    forward = np.array([np.cos(heading), np.sin(heading)])
    left = np.array([-forward[1], forward[0]])
    frame = render_frame(one_v_one(home_heading=heading), PARAMS_1V1)
    empty = render_frame(one_v_one(home=(-40.0, -30.0)), PARAMS_1V1)
    # Legs reach 3 units to each side; beyond the body (radius 1) they are team-coloured.
    for d in (1.5, 2.0, 2.7):
        assert pixel(frame, centre + d * left) == HOME_COLOUR
        assert pixel(frame, centre - d * left) == HOME_COLOUR
    # Along the heading beyond the body there is the facing line, then grass; behind, grass.
    for d in (2.6, 3.0, -1.6, -2.5):
        point = centre + d * forward
        assert pixel(frame, point) != HOME_COLOUR
        assert pixel(frame, point) == pixel(empty, point)
    col, row = np.rint(world_to_pixel(centre + 1.5 * forward, params=PARAMS_1V1)).astype(int)
    patch = frame[row - 1 : row + 2, col - 1 : col + 2].reshape(-1, 3)
    assert (patch == FACING_COLOUR).all(axis=-1).any()


def test_score_and_step_change_only_the_header() -> None:
    level = render_frame(one_v_one(score=(0, 0)), PARAMS_1V1)
    ahead = render_frame(one_v_one(score=(3, 1)), PARAMS_1V1)
    later = render_frame(one_v_one(t=123), PARAMS_1V1)
    for other in (ahead, later):
        assert (other[:HEADER_ROWS] != level[:HEADER_ROWS]).any()
        np.testing.assert_array_equal(other[HEADER_ROWS:], level[HEADER_ROWS:])


def test_game_selects_one_game_of_a_batch() -> None:
    params = EnvParams.for_team_size(3)
    state = core.reset(params, num_games=4, seed=7)
    np.testing.assert_array_equal(
        render_frame(state, params, game=2), render_frame(state.take([2]), params)
    )
    assert (render_frame(state, params, game=1) != render_frame(state, params, game=2)).any()
    with pytest.raises(IndexError, match="outside the batch of 4"):
        render_frame(state, params, game=4)


def test_parallel_env_renders_rgb_frames() -> None:
    env = FootballParallelEnv(team_size=2, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame is not None
    assert frame.shape == (*frame_size(env.params), 3)
    assert frame.dtype == np.uint8


class ForwardTeam:
    """Stand-in team: every player walks straight ahead at `move`."""

    def __init__(self, move: float) -> None:
        self.move = move

    def act(self, obs: Observation) -> np.ndarray:
        b, n = obs["self"].shape[:2]
        return np.broadcast_to(np.array([self.move, 0.0]), (b, n, 2)).copy()


def test_match_frames_renders_the_stepped_game() -> None:
    params = EnvParams.for_team_size(2, episode_length=30)
    frames = list(match_frames(params, ForwardTeam(1.0), ForwardTeam(0.5), seed=3, steps=6))
    assert len(frames) == 7  # kick-off + 6 steps
    # Replay by hand: same seed, home players move 1, away players 0.5, no rotation.
    state = core.reset(params, num_games=1, seed=3)
    np.testing.assert_array_equal(frames[0], render_frame(state, params))
    actions = np.zeros((1, 4, 2))
    actions[0, :2, 0], actions[0, 2:, 0] = 1.0, 0.5
    for _ in range(6):
        state, _ = core.step(state, actions, params, auto_reset=False)
    np.testing.assert_array_equal(frames[-1], render_frame(state, params))


def test_match_frames_plays_at_most_one_episode() -> None:
    params = EnvParams.for_team_size(1, episode_length=10)
    assert len(list(match_frames(params, ForwardTeam(1.0), ForwardTeam(1.0), seed=0))) == 11
    with pytest.raises(ValueError, match=r"steps must be in 1\.\.10"):
        next(match_frames(params, ForwardTeam(1.0), ForwardTeam(1.0), seed=0, steps=11))


def test_a_recording_renders_like_the_live_game(tmp_path) -> None:
    params = EnvParams.for_team_size(2, episode_length=30)
    live = list(match_frames(params, ForwardTeam(1.0), ForwardTeam(0.5), seed=3, steps=8))
    recording = record_match(params, ForwardTeam(1.0), ForwardTeam(0.5), seed=3, steps=8)
    frames = list(render_recording(recording, team_names=("a", "b")))
    assert len(frames) == recording.num_steps + 1 == 9
    # Positions are kept as float32 (1e-5 units at |x| = 50): at most a few edge pixels move.
    for frame, reference in zip(frames, live, strict=True):
        changed = (frame[HEADER_ROWS:] != reference[HEADER_ROWS:]).any(axis=-1)
        assert changed.mean() < 1e-3
    # One drawing path: a recorded frame is `draw_frame` of its arrays, like a live state.
    np.testing.assert_array_equal(
        frames[5], render_frame(recording.state(5), params, team_names=("a", "b"))
    )
    np.testing.assert_array_equal(
        frames[5],
        draw_frame(
            params,
            pos=recording.pos[5],
            heading=recording.heading[5],
            ball_pos=recording.ball_pos[5],
            score=(0, 0),
            t=5,
            team_names=("a", "b"),
        ),
    )
    assert write_video(render_recording(recording, scale=2.0), tmp_path / "r.gif") == 9
    assert len(imageio.mimread(tmp_path / "r.gif")) == 9


def short_clip(count: int = 5, scale: float = 2.0) -> list[np.ndarray]:
    params = EnvParams.for_team_size(1, episode_length=count)
    return list(
        match_frames(
            params, ForwardTeam(1.0), ForwardTeam(1.0), seed=0, steps=count - 1, scale=scale
        )
    )


def test_gif_round_trip(tmp_path) -> None:
    frames = short_clip()
    path = tmp_path / "clips" / "nested" / "match.gif"
    assert write_video(frames, path, fps=10) == 5
    back = imageio.mimread(path)
    assert len(back) == 5
    assert back[0].shape[:2] == frames[0].shape[:2] == (168, 220)
    # One shared palette: the few colours of a frame come back within quantisation error.
    assert np.abs(back[3][..., :3].astype(int) - frames[3]).max() <= 16


def test_mp4_round_trip_from_a_generator(tmp_path) -> None:
    frames = short_clip()
    path = tmp_path / "out" / "match.mp4"
    assert write_video(iter(frames), path, fps=20) == 5
    with imageio.get_reader(path) as reader:
        back = list(reader.iter_data())
        assert reader.get_meta_data()["codec"] == "h264"
    assert len(back) == 5
    assert back[0].shape == (168, 220, 3)
    assert np.abs(back[2].astype(int) - frames[2]).mean() < 8  # lossy, but the same picture


def test_mp4_pads_odd_frames_to_even(tmp_path) -> None:
    frames = [frame[:-1, :-1] for frame in short_clip(count=2)]  # 167 x 219
    write_video(frames, tmp_path / "odd.mp4")
    with imageio.get_reader(tmp_path / "odd.mp4") as reader:
        back = list(reader.iter_data())
    assert [frame.shape for frame in back] == [(168, 220, 3)] * 2


def test_write_video_rejects_bad_input(tmp_path) -> None:
    frames = short_clip(count=2)
    with pytest.raises(ValueError, match=r"unknown extension '\.avi'.*\.mp4, \.gif"):
        write_video(frames, tmp_path / "match.avi")
    assert not (tmp_path / "match.avi").exists()
    with pytest.raises(ValueError, match="no frames"):
        write_video([], tmp_path / "empty.gif")
    with pytest.raises(ValueError, match="frame 1 has shape"):
        write_video([frames[0], frames[1][:-2]], tmp_path / "mixed.gif")
    with pytest.raises(ValueError, match="RGB uint8"):
        write_video([frames[0].astype(np.float32)], tmp_path / "float.mp4")
