"""Localisation: hand-worked fits, exact recovery from noise-free views, and the recorded
fullstate_cycles.txt, where the server sent Alpha 2 its true pose (fullstate) beside each see."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rcss_bridge.perception.localisation import (
    Localiser,
    Pose,
    dead_reckon,
    fit_pose,
    normalize_angle,
    turn_angle,
)
from rcss_bridge.protocol.landmarks import LANDMARKS
from rcss_bridge.protocol.messages import FullState, See, SeenLandmark, SeenLine, SenseBody, Think
from rcss_bridge.protocol.parse import parse_message

TYPE_1_DECAY = 0.459309  # Alpha 2 plays as player_type 1 in fullstate_cycles.txt


def test_fit_pose_worked_example():
    # A player at (10, 20) facing +y (head 90). Flag A at (10, 30) is 10 straight ahead
    # (direction 0); flag B at (0, 20) is 10 away towards -x = head + 90 (direction 90).
    x, y, head = fit_pose(
        landmarks=np.array([[10.0, 30.0], [0.0, 20.0]]),
        distances=np.array([10.0, 10.0]),
        directions=np.array([0.0, 90.0]),
    )
    assert (x, y, head) == pytest.approx((10.0, 20.0, 90.0))


def test_fit_pose_recovers_any_pose_from_exact_views():
    rng = np.random.default_rng(0)
    names = list(LANDMARKS)
    for _ in range(50):
        x, y = rng.uniform(-52, 52), rng.uniform(-34, 34)
        head = rng.uniform(-180, 180)
        chosen = rng.choice(len(names), size=rng.integers(2, 8), replace=False)
        flags = np.array([LANDMARKS[names[i]] for i in chosen])  # [N, 2]
        offset = flags - [x, y]
        distances = np.hypot(offset[:, 0], offset[:, 1])
        directions = np.degrees(np.arctan2(offset[:, 1], offset[:, 0])) - head
        fitted = fit_pose(landmarks=flags, distances=distances, directions=directions)
        assert fitted[:2] == pytest.approx((x, y), abs=1e-9)
        assert normalize_angle(fitted[2] - head) == pytest.approx(0.0, abs=1e-9)


def test_dead_reckon_and_turn_angle():
    # speed 0.24 at 3 degrees from head 0, decay 0.4: the step was 0.24 / 0.4 = 0.6 long
    x, y = dead_reckon(x=0.0, y=0.0, head=0.0, speed=0.24, speed_dir=3.0, player_decay=0.4)
    assert (x, y) == pytest.approx(
        (0.6 * math.cos(math.radians(3)), 0.6 * math.sin(math.radians(3)))
    )
    # (turn 200) clips to 180; at speed 0.3 with inertia 5 it turns 180 / 2.5 = 72 degrees
    assert turn_angle(moment=200.0, speed=0.3, inertia_moment=5.0) == pytest.approx(72.0)
    assert turn_angle(moment=-90.0, speed=0.0, inertia_moment=5.0) == -90.0


def cycles(transcripts, name: str):
    """(sense_body, see or None, fullstate or None) per cycle of a transcript, in order."""
    body = see = state = None
    for line in transcripts.received(name):
        message = parse_message(line)
        if isinstance(message, SenseBody):
            body, see, state = message, None, None
        elif isinstance(message, See):
            see = message
        elif isinstance(message, FullState):
            state = message
        elif isinstance(message, Think) and body is not None:
            yield body, see, state


def test_fit_matches_the_true_pose_in_the_transcript(transcripts):
    fits = 0
    for _, see, state in cycles(transcripts, "fullstate_cycles.txt"):
        if see is None or state is None:
            continue
        (true,) = [p for p in state.players if (p.side, p.unum) == ("l", 2)]
        seen = [m for m in see.landmarks if m.name in LANDMARKS]
        x, y, head = fit_pose(
            landmarks=np.array([LANDMARKS[m.name] for m in seen if m.name]),
            distances=np.array([m.distance for m in seen]),
            directions=np.array([m.direction for m in seen]),
        )
        # e.g. see 1 from (-10, 5) facing 0: ((f c) 11.1 -27) where the exact values are
        # hypot(10, 5) = 11.18 and atan2(-5, 10) = -26.6 degrees
        assert math.hypot(x - true.x, y - true.y) < 0.25
        assert abs(normalize_angle(head - (true.body + true.neck))) < 0.5
        fits += 1
    assert fits == 3


def test_localiser_follows_the_true_pose(transcripts):
    localiser = Localiser(player_decay=TYPE_1_DECAY)
    kinds = []
    for body, see, state in cycles(transcripts, "fullstate_cycles.txt"):
        pose = localiser.update(body, see)
        assert pose is not None
        assert state is not None
        (true,) = [p for p in state.players if (p.side, p.unum) == ("l", 2)]
        assert math.hypot(pose.x - true.x, pose.y - true.y) < 0.25
        assert abs(normalize_angle(pose.body - true.body)) < 0.5
        kinds.append(pose.landmarks > 0)
    # see every second cycle (normal view width); the other cycles are dead reckoning
    assert kinds == [True, False, True, False, True, False]


def test_dead_reckoning_from_the_true_pose(transcripts):
    states = {
        body.time: (body, state) for body, _, state in cycles(transcripts, "fullstate_cycles.txt")
    }
    localiser = Localiser(player_decay=TYPE_1_DECAY)
    (start,) = [p for p in states[3][1].players if (p.side, p.unum) == ("l", 2)]
    localiser.reset(x=start.x, y=start.y, body=start.body, neck=start.neck)
    # (sense_body 4 ... (speed 0.24 3)): the true step was (0.5116, 0.0289); 0.24 / 0.4593 = 0.52
    pose = localiser.update(states[4][0])
    (true,) = [p for p in states[4][1].players if (p.side, p.unum) == ("l", 2)]
    assert pose is not None
    assert pose.landmarks == 0
    assert math.hypot(pose.x - true.x, pose.y - true.y) < 0.02


def see_with(landmarks=(), lines=()) -> See:
    return See(time=1, landmarks=tuple(landmarks), lines=tuple(lines), ball=None, players=())


def body_with(speed=0.0, speed_dir=0.0, neck=0.0, collisions=()) -> SenseBody:
    return SenseBody(
        time=1,
        view_quality="high",
        view_width="normal",
        stamina=8000,
        effort=1,
        stamina_capacity=None,
        speed=speed,
        speed_dir=speed_dir,
        head_angle=neck,
        collisions=collisions,
    )


def test_a_line_and_one_flag_fix_the_pose():
    # At (0, 0) facing +x the right goal line is straight ahead: the server reports 90 for a
    # line seen square on, and the goal (g r) at (52.5, 0) lies 52.5 away at direction 0.
    localiser = Localiser()
    pose = localiser.update(
        body_with(),
        see_with([SeenLandmark("g r", True, 52.5, 0.0)], [SeenLine("l r", 52.5, 90.0)]),
    )
    assert pose == Pose(0.0, 0.0, 0.0, 0.0, landmarks=1)


def test_no_pose_before_a_fix_then_reckoning():
    localiser = Localiser()
    assert localiser.update(body_with(speed=0.2)) is None
    localiser.reset(x=1.0, y=2.0, body=90.0, neck=-30.0)  # head 60
    # the neck turns to +30 (head 90 + 30 = 120) and the body turns 10: head 60 + 10 + 60 = 130
    pose = localiser.update(body_with(speed=0.2, speed_dir=-130.0, neck=30.0), turned=10.0)
    assert pose is not None
    assert pose.head == pytest.approx(130.0)
    assert pose.body == pytest.approx(100.0)
    # moved 0.2 / 0.4 = 0.5 along head + speed_dir = 0, i.e. +x
    assert (pose.x, pose.y) == pytest.approx((1.5, 2.0))


@pytest.mark.parametrize("hit", [("player",), ("ball",), ("post",), ("ball", "player")])
def test_a_collision_reckons_with_the_velocity_the_server_turned_round(hit) -> None:
    """rcssserver moved the player by v, pushed it out of what it hit and then multiplied
    v by player_decay and by -0.1: a reported 0.02 backwards (head 0, speed_dir 180) means
    it had moved 0.02 / 0.4 / 0.1 = 0.5 forwards."""
    localiser = Localiser()
    localiser.reset(x=1.0, y=2.0, body=0.0)
    pose = localiser.update(body_with(speed=0.02, speed_dir=180.0, collisions=hit))
    assert pose is not None
    assert (pose.x, pose.y) == pytest.approx((1.5, 2.0))
    # without a collision the same report is a step of 0.05 backwards
    localiser.reset(x=1.0, y=2.0, body=0.0)
    pose = localiser.update(body_with(speed=0.02, speed_dir=180.0))
    assert pose is not None
    assert (pose.x, pose.y) == pytest.approx((0.95, 2.0))


def test_min_landmarks():
    with pytest.raises(ValueError, match="at least 2"):
        Localiser(min_landmarks=1)
