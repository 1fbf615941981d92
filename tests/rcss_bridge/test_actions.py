"""Action modes: hybrid selectors and scaling, simple [move, rotate] with owed rotation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rcss_bridge.contract.actions import (
    HYBRID_SIZE,
    TURN_STEP,
    ActionLimits,
    BodyCommand,
    action_space,
    body_turn,
    equivalent_action,
    hybrid_action,
    hybrid_command,
    scale,
    simple_command,
)

LIMITS = ActionLimits()  # rcssserver 19 defaults


def hybrid(selector: int, **values: float) -> np.ndarray:
    action = np.full(HYBRID_SIZE, -1.0)
    action[selector] = 0.5
    names = ("dash_power", "dash_dir", "kick_power", "kick_dir", "tackle_dir", "turn")
    for i, name in enumerate(names):
        action[5 + i] = values.get(name, 0.0)
    return action


def test_scale_worked_examples():
    assert scale(value=-1.0, low=0.0, high=100.0) == 0.0
    assert scale(value=0.5, low=0.0, high=100.0) == 75.0  # (0.5 + 1) / 2 * 100
    assert scale(value=0.25, low=-180.0, high=180.0) == 45.0  # -180 + 1.25 / 2 * 360
    assert scale(value=3.0, low=-100.0, high=100.0) == 100.0  # clipped


def test_hybrid_selects_the_largest():
    # dash: power 0.5 -> 75 of [0, 100], direction -0.5 -> -90 of [-180, 180]
    command = hybrid_command(action=hybrid(0, dash_power=0.5, dash_dir=-0.5), limits=LIMITS)
    assert command == BodyCommand("dash", 75.0, -90.0)
    assert command.text() == "(dash 75.0 -90.0)"
    # kick: power 0.6 -> -100 + 1.6 / 2 * 200 = 60 of [-100, 100]; direction 0.1 -> 18
    command = hybrid_command(action=hybrid(1, kick_power=0.6, kick_dir=0.1), limits=LIMITS)
    assert command.kind == "kick"
    assert (command.value, command.direction) == pytest.approx((60.0, 18.0))
    assert hybrid_command(action=hybrid(2, tackle_dir=-1.0), limits=LIMITS).text() == (
        "(tackle -180.0)"
    )
    assert hybrid_command(action=hybrid(3, turn=0.25), limits=LIMITS).text() == "(turn 45.0)"
    assert hybrid_command(action=hybrid(4), limits=LIMITS).text() == ""


def test_hybrid_ties_go_to_the_first_selector():
    assert hybrid_command(action=np.zeros(HYBRID_SIZE), limits=LIMITS).kind == "dash"


def test_hybrid_action_inverts_hybrid_command():
    for command in (
        BodyCommand("dash", 30.0, 45.0),
        BodyCommand("kick", 100.0, -30.0),
        BodyCommand("tackle", direction=90.0),
        BodyCommand("turn", -60.0),
        BodyCommand("none"),
    ):
        back = hybrid_command(action=hybrid_action(command=command, limits=LIMITS), limits=LIMITS)
        assert back.kind == command.kind
        assert (back.value, back.direction) == pytest.approx((command.value, command.direction))


def test_hybrid_rejects_a_wrong_shape():
    with pytest.raises(ValueError, match="shape"):
        hybrid_command(action=np.zeros(2), limits=LIMITS)


def simple(move, rotate, owed=0.0, speed=0.0, kickable=False):
    return simple_command(
        move=move,
        rotate=rotate,
        owed=owed,
        speed=speed,
        kickable=kickable,
        limits=LIMITS,
        kick_power=100.0,
    )


def test_simple_full_rotate_turns_0_4_rad_through_the_inertia():
    # rotate 1 owes degrees(0.4) = 22.918; at speed 0.2 the server divides the moment by
    # 1 + 5 * 0.2 = 2, so the moment is 45.837 and the body turns 22.918
    command, owed = simple(1.0, 1.0, speed=0.2)
    assert command.kind == "turn"
    assert command.value == pytest.approx(2 * TURN_STEP)
    assert body_turn(command=command, speed=0.2, inertia_moment=5.0) == pytest.approx(TURN_STEP)
    assert owed == 0.0
    # rotate -1 turns the other way (anticlockwise: a negative moment)
    command, _ = simple(0.0, -1.0)
    assert command.value == pytest.approx(-math.degrees(0.4))


def test_simple_small_rotations_are_owed_until_a_step_is_due():
    # rotate 0.5: 11.46 owed, below a full step: dash now, turn 22.92 next cycle
    command, owed = simple(0.8, 0.5)
    assert command == BodyCommand("dash", 80.0, 0.0)
    assert owed == pytest.approx(TURN_STEP / 2)
    command, owed = simple(0.8, 0.5, owed=owed)
    assert command.kind == "turn"
    assert command.value == pytest.approx(TURN_STEP)
    assert owed == 0.0


def test_simple_turn_clipped_by_the_moment_range_leaves_the_rest_owed():
    # owed 170 + 22.918 at speed 1: moment (192.918 * 6) clips to 180, turning 30
    command, owed = simple(1.0, 1.0, owed=170.0, speed=1.0)
    assert command.value == 180.0
    assert owed == pytest.approx(170.0 + TURN_STEP - 30.0)


def test_simple_backward_dash_and_no_command():
    assert simple(-0.5, 0.0)[0] == BodyCommand("dash", 50.0, 180.0)
    assert simple(-0.5, 0.0)[0].text() == "(dash 50.0 180.0)"
    assert simple(0.0, 0.0) == (BodyCommand("none"), 0.0)
    # no move: whatever rotation is owed is turned now
    command, owed = simple(0.0, 0.1)
    assert command.value == pytest.approx(0.1 * TURN_STEP)
    assert owed == 0.0


def test_simple_kicks_ahead_when_kickable_unless_a_turn_is_due():
    command, owed = simple(0.3, 0.2, kickable=True)
    assert command == BodyCommand("kick", 100.0, 0.0)
    assert owed == pytest.approx(0.2 * TURN_STEP)
    assert simple(0.3, 1.0, kickable=True)[0].kind == "turn"


def test_equivalent_action():
    # a dash of 50 at 180 is half a move backwards; a turn of 45.837 at speed 0.2 turns
    # 22.918 = one full rotate
    assert equivalent_action(command=BodyCommand("dash", 50.0, 180.0), speed=0.0,
                             limits=LIMITS) == pytest.approx((-0.5, 0.0))  # fmt: skip
    turn = BodyCommand("turn", 2 * TURN_STEP)
    assert equivalent_action(command=turn, speed=0.2, limits=LIMITS) == pytest.approx((0, 1))
    assert equivalent_action(command=BodyCommand("turn", 180.0), speed=0.0,
                             limits=LIMITS) == (0.0, 1.0)  # fmt: skip
    assert equivalent_action(command=BodyCommand("kick", 100.0), speed=0.0,
                             limits=LIMITS) == (0.0, 0.0)  # fmt: skip


def test_limits_from_server_params(transcripts):
    from rcss_bridge.protocol.parse import parse_message

    server = parse_message(transcripts.first("player_handshake.txt", "(server_param"))
    player = parse_message(transcripts.first("player_handshake.txt", "(player_type (id 0)"))
    limits = ActionLimits.from_server(server.params, player.params)  # type: ignore[union-attr]
    assert limits == ActionLimits()  # the defaults are rcssserver 19's own values
    assert limits.kickable_distance == pytest.approx(0.3 + 0.7 + 0.085)


def test_action_spaces():
    assert action_space("hybrid").shape == (11,)
    assert action_space("simple").shape == (2,)
    assert (action_space("simple").low == -1).all()
