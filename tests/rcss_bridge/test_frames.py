"""Server frame (y down, clockwise degrees) to football_env's canonical frames, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rcss_bridge.contract.frames import (
    Scales,
    canonical_angle,
    canonical_heading,
    canonical_xy,
    egocentric,
    server_direction,
    server_xy,
)


def test_left_team_flips_y_only():
    # (10, 5) in the server is 5 m below the x axis on the monitor: y = -5 with y up
    assert canonical_xy(np.array([10.0, 5.0]), "l").tolist() == [10.0, -5.0]


def test_right_team_is_turned_by_pi():
    # the right team attacks -x: its canonical frame is the y-up world turned by pi,
    # (10, -5) -> (-10, 5)
    assert canonical_xy(np.array([10.0, 5.0]), "r").tolist() == [-10.0, 5.0]
    both = np.array([[1.0, 2.0], [-3.0, 4.0]])
    assert server_xy(canonical_xy(both, "r"), "r").tolist() == both.tolist()


@pytest.mark.parametrize(
    ("direction", "side", "expected"),
    [
        (0.0, "l", 0.0),  # facing the right goal: canonical +x
        (90.0, "l", -math.pi / 2),  # facing +y (down): -pi/2 with y up
        (-45.0, "l", math.pi / 4),
        (180.0, "r", 0.0),  # the right team facing the left goal attacks canonical +x
        (90.0, "r", math.pi / 2),  # y down in the server, and turned by pi: +pi/2
    ],
)
def test_canonical_angle(direction, side, expected):
    assert canonical_angle(direction, side) == pytest.approx(expected)
    cos, sin = canonical_heading(np.array(direction), side)
    assert (float(cos), float(sin)) == pytest.approx((math.cos(expected), math.sin(expected)))
    assert server_direction(expected, side) == pytest.approx((direction + 180) % 360 - 180)


def test_clockwise_turns_agree():
    # football_env's positive rotate turns clockwise: the heading decreases. In the server a
    # positive moment turns clockwise too: the direction grows. Both sides see the same.
    for side in ("l", "r"):
        before, after = canonical_angle(10.0, side), canonical_angle(30.0, side)
        assert (after - before + math.pi) % (2 * math.pi) - math.pi == pytest.approx(
            -math.radians(20)
        )


def test_egocentric_worked_example():
    # body at 90 (facing +y, down). A point 3 m further down is ahead (3, 0); a point 2 m
    # towards +x is, facing down the monitor, on the player's left: (0, 2)
    rel = np.array([[0.0, 3.0], [2.0, 0.0]])
    assert egocentric(rel, np.array([90.0, 90.0])) == pytest.approx(np.array([[3, 0], [0, 2]]))


def test_scales_normalise_to_football_ranges():
    scales = Scales()
    assert scales.position(np.array([52.5, -34.0])).tolist() == [1.0, -1.0]
    # a reported velocity of 0.42 at decay 0.4 was a 1.05 m step: player_speed_max
    assert scales.player_displacement(np.array([0.42, 0.0]))[0] == pytest.approx(1.0)
    assert scales.ball_velocity(np.array([1.5, 0.0]))[0] == pytest.approx(0.5)


def test_scales_from_server_params():
    scales = Scales.from_server(
        {"ball_speed_max": 2.5, "ball_decay": 0.9},
        {"player_speed_max": 1.2, "player_decay": 0.5},
    )
    assert (scales.ball_speed_max, scales.ball_decay) == (2.5, 0.9)
    assert (scales.player_speed_max, scales.player_decay) == (1.2, 0.5)
    assert (scales.half_length, scales.half_width) == (52.5, 34.0)
