"""Steering geometry of the handcrafted teams, worked by hand, with the env stepped where a
function predicts what the physics will do."""

from __future__ import annotations

import math

import numpy as np
import pytest

from football_env import EnvParams, make_state, step
from football_env.steering import (
    approach_point,
    defender_count,
    defender_spots,
    ego_to_world,
    kick_guard,
    predict_ball,
    segment_distance,
    steer,
    world_to_ego,
)

P = EnvParams()  # turn 0.4 rad, move 2, radius 1, legs 3, friction 0.9
ONE = EnvParams.for_team_size(1, ball_spawn="centre")
PARK = (40.0, -30.0)  # the away player's spot, far from every ball below


def test_ego_and_world_frames_are_inverse_rotations():
    # Heading +90°: ego x (ahead) is world +y and ego y (left) is world -x.
    c, s = np.array(0.0), np.array(1.0)
    np.testing.assert_allclose(ego_to_world(ego=np.array([1.0, 2.0]), cos=c, sin=s), [-2.0, 1.0])
    np.testing.assert_allclose(world_to_ego(vec=np.array([-2.0, 1.0]), cos=c, sin=s), [1.0, 2.0])


def test_steer_turns_a_full_step_and_moves_by_the_cosine_left():
    # A target 90° to the left: rotate -1 turns 0.4 rad anticlockwise, leaving
    # pi/2 - 0.4 = 1.1708 rad, so move = cos(1.1708) = 0.3894.
    move, rotate = steer(ego_target=np.array([0.0, 5.0]), params=P)
    assert rotate == -1.0
    assert move == pytest.approx(math.cos(math.pi / 2 - 0.4))
    # 0.2 rad to the right: rotate = 0.2 / 0.4 = 0.5 faces it exactly, then full speed.
    move, rotate = steer(ego_target=np.array([math.cos(0.2), -math.sin(0.2)]) * 9, params=P)
    assert (move, rotate) == (pytest.approx(1.0), pytest.approx(0.5))
    # Backwards: a target 3 straight behind is reached walking back at 3 / 2 -> clipped 1.
    np.testing.assert_allclose(
        steer(ego_target=np.array([-3.0, 0.0]), params=P, backwards=True), [-1, 0]
    )
    # ... and 1 behind with move 1 / 2 = 0.5, so the player stops on it.
    np.testing.assert_allclose(
        steer(ego_target=np.array([-1.0, 0.0]), params=P, backwards=True), [-0.5, 0]
    )


def test_predict_ball_matches_a_free_ball_stepped_by_the_env():
    # By hand: v = (2, 1), friction 0.9, 3 steps: (1 - 0.729) / 0.1 = 2.71 -> (5.42, 2.71).
    got = predict_ball(
        ball=np.zeros(2), ball_vel=np.array([2.0, 1.0]), steps=np.array(3.0), friction=0.9
    )
    np.testing.assert_allclose(got, [5.42, 2.71])
    state = make_state(
        ONE, pos=np.array([PARK, (-40.0, 30.0)]), heading=np.zeros(2), ball_pos=(0.0, 0.0),
        ball_vel=(2.0, 1.0),
    )  # fmt: skip
    for _ in range(3):
        state, _ = step(state, np.zeros((1, 2, 2)), ONE)
    np.testing.assert_allclose(state.ball_pos[0], got, atol=1e-12)


def test_segment_distance():
    a, b = np.array([0.0, 0.0]), np.array([10.0, 0.0])
    assert segment_distance(start=a, end=b, point=np.array([4.0, 3.0])) == pytest.approx(3.0)
    # Beyond the end the nearest point is the end: distance from (13, 4) to (10, 0) is 5.
    assert segment_distance(start=a, end=b, point=np.array([13.0, 4.0])) == pytest.approx(5.0)


APPROACH = {"orbit_radius": 5.5, "lane": 4.0, "lead": 8.0, "clearance": 4.5}


def test_approach_point_in_the_lane_runs_through_the_ball():
    # 10 behind and 3 to the side of a ball pushed along +x: inside the lane (3 < 4).
    target, aligned = approach_point(
        pos=np.array([-10.0, 3.0]), ball=np.zeros(2), direction=np.array([1.0, 0.0]), **APPROACH
    )
    assert aligned
    np.testing.assert_allclose(target, [8.0, 0.0])  # lead 8 beyond the ball


def test_approach_point_goes_to_the_spot_behind_when_the_way_is_clear():
    # From (-10, 10) the straight way to the spot (-5.5, 0) stays 5.5 from the ball: clear.
    target, aligned = approach_point(
        pos=np.array([-10.0, 10.0]), ball=np.zeros(2), direction=np.array([1.0, 0.0]), **APPROACH
    )
    assert not aligned
    np.testing.assert_allclose(target, [-5.5, 0.0])


def test_approach_point_circles_a_player_in_front_round_the_ball():
    # At (11, 1), in front of the ball: the way to the spot crosses the ball, so the player
    # takes the tangent that keeps it on its side (y > 0) and passes the ball at 5.5.
    pos = np.array([11.0, 1.0])
    target, aligned = approach_point(
        pos=pos, ball=np.zeros(2), direction=np.array([1.0, 0.0]), **APPROACH
    )
    assert not aligned
    heading = target - pos
    assert heading[0] < 0.0
    assert heading[1] > 0.0  # round the left of the ball, the side it is on
    # The tangent line's distance from the ball is the orbit radius.
    cross = abs(pos[0] * heading[1] - pos[1] * heading[0]) / np.linalg.norm(heading)
    assert cross == pytest.approx(5.5)


def test_kick_guard_holds_back_a_move_that_kicks_the_ball_backwards():
    # Facing away from where the ball should go, ball 2 ahead. Moving 1 (2 units) would
    # bring it onto the leg line and kick it the wrong way. The kicking moves are
    # [(2 - 1) / 2, (2 + 1) / 2] = [0.5, 1.5] (widened by 0.03): the guard takes 0.47.
    ego_ball, wrong_way = np.array([2.0, 0.0]), np.array([-1.0, 0.0])
    guarded = kick_guard(
        ego_ball=ego_ball, actions=np.array([1.0, 0.0]), ego_direction=wrong_way, params=P,
        tolerance=1.0,
    )  # fmt: skip
    np.testing.assert_allclose(guarded, [0.47, 0.0])
    # Facing the right way, the same move is kept: that kick is wanted.
    kept = kick_guard(
        ego_ball=ego_ball, actions=np.array([1.0, 0.0]), ego_direction=-wrong_way, params=P,
        tolerance=1.0,
    )  # fmt: skip
    np.testing.assert_allclose(kept, [1.0, 0.0])
    # A ball 5 to the side is out of the legs' reach (4): nothing to guard.
    side = kick_guard(
        ego_ball=np.array([2.0, 5.0]), actions=np.array([1.0, 0.0]), ego_direction=wrong_way,
        params=P, tolerance=1.0,
    )  # fmt: skip
    np.testing.assert_allclose(side, [1.0, 0.0])


def test_kick_guard_move_really_leaves_the_ball_alone():
    # The scene of the test above in the env: player at the origin facing -x would like the
    # ball to go +x; the ball is 2 ahead of it at (-2, 0).
    state = make_state(
        ONE, pos=np.array([(0.0, 0.0), PARK]), heading=np.array([math.pi, 0.0]),
        ball_pos=(-2.0, 0.0),
    )  # fmt: skip
    for move, kicked in ((1.0, True), (0.47, False)):
        nxt, _ = step(state, np.array([[(move, 0.0), (0.0, 0.0)]]), ONE)
        assert (nxt.ball_vel[0, 0] < -1.0) == kicked


@pytest.mark.parametrize(("size", "expected"), [(1, 0), (2, 1), (3, 1), (5, 2), (11, 5)])
def test_defender_count(size, expected):
    assert defender_count(size) == expected


def test_defender_spots_keeper_and_semicircle():
    spots = defender_spots(
        bearing=np.zeros(5), count=5, radius=18.0, keeper_radius=3.0, spacing=7.0,
        max_angle=1.3, half_length=50.0,
    )  # fmt: skip
    # Keeper 3 out from the goal centre (-50, 0); four on the semicircle of radius 18,
    # 7 apart along it: angles (-1.5, -0.5, 0.5, 1.5) * 7 / 18, ordered by y.
    np.testing.assert_allclose(spots[0], [-47.0, 0.0])
    angles = np.array([-1.5, -0.5, 0.5, 1.5]) * 7.0 / 18.0
    np.testing.assert_allclose(spots[1:], np.c_[-50 + 18 * np.cos(angles), 18 * np.sin(angles)])
    # Turned to a ball far out on the left, the line stops with its end at 1.3 rad.
    turned = defender_spots(
        bearing=np.full(5, 1.5), count=5, radius=18.0, keeper_radius=3.0, spacing=7.0,
        max_angle=1.3, half_length=50.0,
    )  # fmt: skip
    end = np.arctan2(turned[-1, 1], turned[-1, 0] + 50.0)
    assert end == pytest.approx(1.3)
    one = defender_spots(
        bearing=np.zeros(1), count=1, radius=18.0, keeper_radius=3.0, spacing=7.0,
        max_angle=1.3, half_length=50.0,
    )  # fmt: skip
    np.testing.assert_allclose(one, [[-32.0, 0.0]])
