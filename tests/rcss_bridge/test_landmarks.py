"""The landmark table against hand-worked positions and against what the server showed.

Two checks tie the table to the recordings: (1) in fullstate_cycles.txt the player's exact pose
comes with each see, so every seen flag's distance and direction can be predicted; (2) in every
see of every transcript, the seen flags must fit one rigid pose (closed-form 2D Procrustes)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pytest

from rcss_bridge.protocol.landmarks import GOALS, LANDMARKS, LINES, line_head_direction
from rcss_bridge.protocol.messages import FullState, See, SeeGlobal
from rcss_bridge.protocol.parse import parse_message


@pytest.mark.parametrize(
    ("name", "position"),
    [
        ("f c", (0.0, 0.0)),
        ("f c t", (0.0, -34.0)),  # top touch line is y = -34
        ("f r b", (52.5, 34.0)),
        ("g r", (52.5, 0.0)),
        ("f g l b", (-52.5, 7.01)),  # goal_width 14.02 / 2
        ("f p r c", (36.0, 0.0)),  # 52.5 - 16.5
        ("f p l t", (-36.0, -20.16)),  # penalty area width 40.32 / 2
        ("f t l 50", (-50.0, -39.0)),  # 5 m outside the top touch line
        ("f b 0", (0.0, 39.0)),
        ("f r b 30", (57.5, 30.0)),  # 5 m behind the right goal line
        ("f l 0", (-57.5, 0.0)),
    ],
)
def test_hand_worked_positions(name, position):
    assert LANDMARKS[name] == pytest.approx(position)


def test_table_has_53_flags_2_goals_and_is_mirror_symmetric():
    assert len(LANDMARKS) == 55
    assert sorted(n for n in LANDMARKS if n.startswith("g ")) == sorted(GOALS)
    swap_lr = str.maketrans("lr", "rl")
    swap_tb = str.maketrans("tb", "bt")
    for name, (x, y) in LANDMARKS.items():
        assert LANDMARKS[name.translate(swap_lr)] == pytest.approx((-x, y)), name
        assert LANDMARKS[name.translate(swap_tb)] == pytest.approx((x, -y)), name
    assert set(LINES) == {"l t", "l b", "l l", "l r"}


def test_trainer_sees_the_goals_where_the_table_has_them(transcripts):
    look = parse_message(transcripts.first("trainer_session.txt", "(ok look 0 "))
    assert isinstance(look, SeeGlobal)
    assert {g.name: (g.x, g.y) for g in look.landmarks} == {g: LANDMARKS[g] for g in GOALS}


def fullstate_mismatches(transcripts, table: Mapping[str, tuple[float, float]]) -> list[str]:
    """Seen flags of Alpha 2 in fullstate_cycles.txt that the table does not explain.

    The server quantises a flag distance d as round(exp(round(ln d, 0.01)), 0.1), so it is off
    by at most 0.5 % + 0.05; directions are rounded to whole degrees (at most 0.5 off).
    """
    bad = []
    state = None
    for text in transcripts.received("fullstate_cycles.txt"):
        message = parse_message(text)
        if isinstance(message, FullState):
            state = message
        if not isinstance(message, See):
            continue
        assert state is not None
        assert state.time == message.time
        me = next(p for p in state.players if (p.side, p.unum) == ("l", 2))
        for landmark in message.landmarks:
            assert landmark.name is not None
            x, y = table[landmark.name]
            distance = math.hypot(x - me.x, y - me.y)
            direction = math.degrees(math.atan2(y - me.y, x - me.x)) - (me.body + me.neck)
            direction = (direction + 180.0) % 360.0 - 180.0
            if abs(landmark.distance - distance) > 0.0051 * distance + 0.051:
                bad.append(f"{message.time} {landmark.name} distance")
            if abs(landmark.direction - direction) > 0.51:
                bad.append(f"{message.time} {landmark.name} direction")
    return bad


def test_seen_flags_match_the_exact_pose_in_fullstate(transcripts):
    assert fullstate_mismatches(transcripts, LANDMARKS) == []
    moved = dict(LANDMARKS, **{"f p r c": (36.0, 1.0)})  # one flag 1 m off is caught
    assert fullstate_mismatches(transcripts, moved) != []


def fit_pose(see: See) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    """Rigid 2D fit of the seen named flags: position [2], head direction (degrees), residual
    distances [N] and seen distances [N]."""
    named = [(lm.name, lm) for lm in see.landmarks if lm.name in LANDMARKS]
    angles = np.radians([lm.direction for _, lm in named])  # [N]
    distances = np.array([lm.distance for _, lm in named])  # [N]
    seen = distances[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)  # [N, 2]
    world = np.array([LANDMARKS[name] for name, _ in named if name is not None])  # [N, 2]
    seen_c, world_c = seen - seen.mean(0), world - world.mean(0)
    cross = np.sum(seen_c[:, 0] * world_c[:, 1] - seen_c[:, 1] * world_c[:, 0])
    head = math.atan2(cross, np.sum(seen_c * world_c))
    rotation = np.array([[math.cos(head), -math.sin(head)], [math.sin(head), math.cos(head)]])
    position = world.mean(0) - rotation @ seen.mean(0)
    residuals = np.linalg.norm(seen @ rotation.T + position - world, axis=1)  # [N]
    return position, math.degrees(head), residuals, distances


def test_every_see_fits_one_pose(transcripts):
    fitted = 0
    for datagram in transcripts.all_received():
        if not datagram.text.startswith("(see "):
            continue
        see = parse_message(datagram.text)
        assert isinstance(see, See)
        if sum(lm.name in LANDMARKS for lm in see.landmarks) < 3:
            continue
        _, _, residuals, distances = fit_pose(see)
        # half a degree of rounding moves a flag 0.9 % of its distance sideways; allow twice that
        assert np.all(residuals <= 0.02 * distances + 0.3), datagram.where()
        fitted += 1
    assert fitted == 36


def test_seen_lines_give_the_head_direction(transcripts):
    checked = 0
    for datagram in transcripts.all_received():
        see = parse_message(datagram.text) if datagram.text.startswith("(see ") else None
        if not isinstance(see, See) or sum(lm.name in LANDMARKS for lm in see.landmarks) < 3:
            continue
        position, head, _, _ = fit_pose(see)
        if abs(position[0]) >= 52.5 or abs(position[1]) >= 34.0:
            continue  # the line normals flip outside the pitch
        for line in see.lines:
            error = (line_head_direction(line.name, line.direction) - head + 180.0) % 360.0 - 180.0
            assert abs(error) < 1.5, (datagram.where(), line)
            checked += 1
    assert checked == 34
