"""Episodes: kick-off placements, the trainer's reset, referee calls, set pieces, rewards."""

from __future__ import annotations

import numpy as np
import pytest

from football_env.params import FORMATION_11, EnvParams
from rcss_bridge.contract.episode import (
    Placement,
    ball_back_in_play,
    goal_rewards,
    referee_calls,
    reset_commands,
    restart_commands,
    scaled_formation,
    shaped_rewards,
    skips_set_pieces,
    spawn,
)
from rcss_bridge.contract.frames import Scales
from rcss_bridge.contract.observe import Truth
from rcss_bridge.protocol.messages import Hear
from rcss_bridge.protocol.parse import parse_message
from rcss_bridge.protocol.playmodes import PlayMode

HL, HW = 52.5, 34.0


def test_formation_is_scaled_to_the_server_pitch():
    formation = scaled_formation(half_length=HL, half_width=HW)
    # the goalie at football_env's (-49.5, 0) -> -49.5 * 52.5 / 50 = -51.975
    assert formation[0] == pytest.approx([-51.975, 0.0])
    # a defender at (-33, -24.75) -> (-34.65, -24.04)
    assert formation[1] == pytest.approx([-34.65, -24.75 * 34 / 35])
    assert formation.shape == FORMATION_11.shape


def test_formation_spawn_in_own_halves_mirrored():
    params = EnvParams.for_team_size(11, spawn_noise=0.0, ball_spawn="centre")
    placement = spawn(rng=np.random.default_rng(0), params=params, half_length=HL, half_width=HW)
    formation = scaled_formation(half_length=HL, half_width=HW)
    # home (left): the formation with y flipped into the server's y-down frame
    assert placement.pos[:11] == pytest.approx(formation * [1, -1])
    # away (right): mirrored through the centre spot, facing the other way
    assert placement.pos[11:] == pytest.approx(-placement.pos[:11])
    assert placement.ball.tolist() == [0.0, 0.0]
    assert (placement.body >= -180).all()
    assert (placement.body < 180).all()


def test_random_spawn_and_ball():
    params = EnvParams(team_sizes=(3, 2), spawn="random", ball_spawn="random")
    rng = np.random.default_rng(1)
    for _ in range(20):
        placement = spawn(rng=rng, params=params, half_length=HL, half_width=HW)
        assert (placement.pos[:3, 0] <= 0).all()
        assert (placement.pos[3:, 0] >= 0).all()
        assert (np.abs(placement.pos[:, 1]) <= HW).all()
        assert (np.abs(placement.ball) <= [HL - 5, HW - 5]).all()


def test_spawn_headings_are_mirrored_for_the_right_team():
    # football_env draws h for each player and turns the away team's by pi; in the server
    # a heading h is the direction -degrees(h), so the away team gets -degrees(h + pi)
    params = EnvParams(team_sizes=(1, 1), spawn="random")
    placement = spawn(rng=np.random.default_rng(2), params=params, half_length=HL, half_width=HW)
    rng = np.random.default_rng(2)
    rng.uniform([-HL, -HW], [0.0, HW], size=(1, 2))
    h_home = rng.uniform(-np.pi, np.pi, size=1)
    rng.uniform([-HL, -HW], [0.0, HW], size=(1, 2))
    h_away = rng.uniform(-np.pi, np.pi, size=1)
    wrap = lambda d: (d + 180) % 360 - 180  # noqa: E731
    assert placement.body == pytest.approx(
        [wrap(-np.degrees(h_home[0])), wrap(-np.degrees(h_away[0] + np.pi))]
    )


def test_reset_commands():
    placement = Placement(
        pos=np.array([[-10.0, 5.0], [20.0, -3.5]]),
        body=np.array([30.0, 180.0]),
        ball=np.array([1.0, 2.0]),
    )
    keys = [("home", 1), ("away", 1)]
    assert reset_commands(placement=placement, keys=keys, start=True) == [
        "(change_mode before_kick_off)",
        "(move (player home 1) -10.0 5.0 30.0 0.0 0.0)",
        "(move (player away 1) 20.0 -3.5 180.0 0.0 0.0)",
        "(move (ball) 1.0 2.0 0 0.0 0.0)",
        "(recover)",
        "(start)",
        "(change_mode play_on)",
    ]
    assert "(start)" not in reset_commands(placement=placement, keys=keys, start=False)


def hears(*calls: str) -> list[Hear]:
    return [Hear(time=1, sender="referee", message=call) for call in calls]


def test_referee_calls_from_the_recorded_session(transcripts):
    # referee_events.txt: a kick-in, a goal kick, a corner, then a goal by the right team
    trainer = [parse_message(line) for line in transcripts.received("referee_events.txt")]
    heard = [m.message for m in trainer if isinstance(m, Hear)]
    assert "goal_r_1" in heard
    calls = referee_calls(trainer)
    assert calls.goals == (0, 1)
    # after the goal the referee called kick_off_l: a restart the env's own kick-off replaces
    assert calls.restart is PlayMode.KICK_OFF_L


def test_referee_calls_by_hand():
    assert referee_calls(hears("kick_in_r")).restart is PlayMode.KICK_IN_R
    assert referee_calls(hears("kick_in_r", "play_on")).restart is None
    assert referee_calls(hears("drop_ball")).restart is None  # the referee plays on itself
    assert referee_calls(hears("goal_l_3")).goals == (1, 0)
    assert referee_calls(hears("foul_charge_l", "free_kick_r")).restart is PlayMode.FREE_KICK_R
    said = [Hear(time=1, sender="referee", message="goal_l_1", quoted=True)]  # trainer's say
    assert referee_calls(said).goals == (0, 0)


def test_skips_set_pieces():
    assert skips_set_pieces(set_pieces="skip", shaping=False)
    assert not skips_set_pieces(set_pieces="play", shaping=True)
    assert skips_set_pieces(set_pieces="auto", shaping=True)
    assert not skips_set_pieces(set_pieces="auto", shaping=False)


def test_ball_back_in_play_over_a_touch_line():
    # at (10, 33.5) moving (1, 2): it would be at (11, 35.5), past y = 34; back 1 m inside
    # at (11, 33), y velocity reflected, both components damped: (0.6, -1.2)
    pos, vel = ball_back_in_play(
        pos=np.array([10.0, 33.5]), vel=np.array([1.0, 2.0]), half_length=HL, half_width=HW
    )
    assert pos == pytest.approx([11.0, 33.0])
    assert vel == pytest.approx([0.6, -1.2])


def test_ball_back_in_play_in_a_corner():
    # past both lines: both components reflected, damped twice (0.36), as football_env's walls
    pos, vel = ball_back_in_play(
        pos=np.array([-52.0, -33.8]), vel=np.array([-1.0, -0.5]), half_length=HL, half_width=HW
    )
    assert pos == pytest.approx([-51.5, -33.0])
    assert vel == pytest.approx([0.36, 0.18])


def truth(ball_pos, ball_vel, pos=((0.0, 0.0),), vel=((0.0, 0.0),)) -> Truth:
    return Truth(
        pos=np.array(pos, dtype=float),
        body=np.zeros(len(pos)),
        vel=np.array(vel, dtype=float),
        ball_pos=np.array(ball_pos, dtype=float),
        ball_vel=np.array(ball_vel, dtype=float),
    )


def test_restart_commands():
    before = truth((10.0, 33.5), (1.0, 2.0))
    assert restart_commands(mode=PlayMode.KICK_IN_L, before=before, scales=Scales()) == [
        "(move (ball) 11.0 33.0 0 0.6 -1.2)",
        "(change_mode play_on)",
    ]
    assert restart_commands(mode=PlayMode.OFFSIDE_R, before=before, scales=Scales()) == [
        "(change_mode play_on)"
    ]


def test_shaped_rewards_worked_example():
    # ball at (0, 0), reported velocity (0.94, 0) after the cycle: it moved 0.94 / 0.94 = 1 m
    # towards +x, the right goal: b_home = 1, b_away = -1, in football_env's units x 5 / 3.
    # Home player at (-10, 0) moved (0.4 / 0.4) = 1 m towards the ball: a = 1 x 2 / 1.05;
    # away player at (0, 10) moved 1 m along +x, across the direction to the ball: a = 0.
    params = EnvParams(team_sizes=(1, 1))
    before = truth((0.0, 0.0), (0.0, 0.0), pos=((-10.0, 0.0), (0.0, 10.0)), vel=((0, 0), (0, 0)))
    after = truth((0.94, 0.0), (0.94, 0.0), pos=((-9.0, 0.0), (1.0, 10.0)),
                  vel=((0.4, 0.0), (0.4, 0.0)))  # fmt: skip
    rewards = shaped_rewards(before=before, after=after, n_home=1, params=params, scales=Scales())
    b = 5.0 / 3.0
    assert rewards == pytest.approx([0.05 * 2 / 1.05 + 0.1 * b, -0.1 * b], abs=1e-6)


def test_goal_rewards():
    assert goal_rewards(goals=(1, 0), n_home=2, n_players=3, reward=1.0).tolist() == [1, 1, -1]
    assert goal_rewards(goals=(0, 1), n_home=1, n_players=2, reward=1.0).tolist() == [-1, 1]
