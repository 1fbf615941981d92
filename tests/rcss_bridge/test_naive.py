"""The naive rcssserver team's decisions on hand-made messages."""

from __future__ import annotations

import pytest

from rcss_bridge.contract.actions import NO_COMMAND, BodyCommand
from rcss_bridge.naive import NaivePlayer, kick_direction
from rcss_bridge.perception.localisation import Pose
from rcss_bridge.protocol.messages import See, SeenBall, SeenLandmark, SenseBody


def body(neck: float = 0.0) -> SenseBody:
    return SenseBody(
        time=5,
        view_quality="high",
        view_width="normal",
        stamina=8000,
        effort=1,
        stamina_capacity=None,
        speed=0.0,
        speed_dir=0.0,
        head_angle=neck,
    )


def see(ball: SeenBall | None, *landmarks: SeenLandmark) -> See:
    return See(time=5, landmarks=landmarks, lines=(), ball=ball, players=())


def test_kick_direction_worked_example():
    # body = head - neck = 30 - (-60) = 90; the goal at (10, 10) is at 45 degrees: 45 - 90 = -45
    pose = Pose(0.0, 0.0, head=30.0, neck=-60.0, landmarks=2)
    assert kick_direction(pose=pose, goal=(10.0, 10.0)) == pytest.approx(-45.0)


def test_kicks_at_the_seen_goal():
    player = NaivePlayer(side="l")
    # goal (g r) seen 20 degrees right of the head, the head turned 10 from the body: kick at 30
    messages = [body(neck=10.0), see(SeenBall(0.8, 5.0), SeenLandmark("g r", True, 30.0, 20.0))]
    assert player.act(messages) == "(kick 100.0 30.0)"


def test_right_side_kicks_at_the_left_goal():
    player = NaivePlayer(side="r")
    both = (SeenLandmark("g r", True, 30.0, 20.0), SeenLandmark("g l", True, 70.0, -15.0))
    assert player.act([body(), see(SeenBall(0.5, 0.0), *both)]) == "(kick 100.0 -15.0)"


def test_kicks_by_the_pose_when_the_goal_is_out_of_view():
    player = NaivePlayer(side="l")
    # (f c) at 10 straight ahead and (f c t) at 34 to the left: the player is at (-10, 0)
    # facing +x, so the goal (52.5, 0) is straight ahead
    flags = (SeenLandmark("f c", False, 10.0, 0.0), SeenLandmark("f c t", False, 35.44, -73.61))
    command = player.act([body(), see(SeenBall(0.9, 30.0), *flags)])
    assert command.startswith("(kick 100.0 ")
    assert float(command.split()[2].rstrip(")")) == pytest.approx(0.0, abs=0.5)


def test_turns_to_the_ball_then_dashes():
    player = NaivePlayer(side="l")
    # ball 25 degrees left of the head, the head 5 degrees right of the body: turn -20
    assert player.act([body(neck=5.0), see(SeenBall(12.0, -25.0))]) == "(turn -20.0)"
    assert player.act([body(), see(SeenBall(12.0, 4.0))]) == "(dash 100.0)"
    # no see this cycle: keep dashing
    assert player.act([body()]) == "(dash 100.0)"


def test_searches_when_the_ball_is_not_seen():
    player = NaivePlayer(side="l")
    assert player.act([body(), see(None)]) == "(turn 60.0)"
    assert player.act([body()]) == "(turn 60.0)"


def test_does_not_repeat_a_kick_or_an_aiming_turn():
    player = NaivePlayer(side="l")
    player.act([body(), see(SeenBall(0.5, 0.0))])
    assert player.act([body()]) == ""
    player.act([body(), see(SeenBall(10.0, 50.0))])
    assert player.act([body()]) == ""


def test_no_body_no_command():
    assert NaivePlayer(side="l").act([]) == ""


def test_decide_gives_the_command_of_act():
    player = NaivePlayer(side="l")
    assert player.decide([body(neck=5.0), see(SeenBall(12.0, -25.0))]) == BodyCommand("turn", -20.0)
    assert player.decide([body(), see(SeenBall(12.0, 4.0))]) == BodyCommand("dash", 100.0)
    assert player.decide([]) == NO_COMMAND


def test_reset_forgets_the_last_command_and_takes_the_placement():
    player = NaivePlayer(side="l")
    assert player.act([body(), see(SeenBall(12.0, 4.0))]) == "(dash 100.0)"
    player.reset(x=-10.0, y=5.0, body=90.0)
    assert player.act([body()]) == ""  # the dash is not repeated after a kick-off
    pose = player.localiser.pose
    assert pose is not None
    assert (pose.x, pose.y, pose.body) == pytest.approx((-10.0, 5.0, 90.0))
