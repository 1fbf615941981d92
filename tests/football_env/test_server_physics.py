"""Hand-worked cases of `physics="rcss"`, each against a rule of rcssserver 19
(`football_env.server_model`; the server's source: player.cpp, object.cpp, stadium.cpp,
referee.cpp), without the server's noise (`rcss_noise=0`) unless the noise is the subject.

Every case is a 1v1 game with the away player parked far from the ball and still.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from football_env import EnvParams, make_state, step
from football_env.core import reset
from football_env.kernels import kernel_params
from football_env.observation import BALL, G_TEAM, SELF, observe
from football_env.params import FORMATION_11
from football_env.server_kernels import DASH, KICK, NONE, TURN, command_step_kernel
from football_env.server_model import SERVER_MODEL as M
from football_env.state import mirror

PARAMS = EnvParams.rcss(1, shaping=False, ball_spawn="centre", rcss_noise=0.0)
FAR = (-40.0, -30.0)
TURN_STEP = math.degrees(0.4)


def state_of(*, player=(0.0, 0.0), heading=0.0, vel=(0.0, 0.0), ball=(10.0, 10.0),
             ball_vel=(0.0, 0.0), params=PARAMS):  # fmt: skip
    return make_state(
        params,
        pos=np.array([player, FAR]),
        heading=np.array([heading, 0.0]),
        vel=np.array([vel, (0.0, 0.0)]),
        ball_pos=np.array(ball),
        ball_vel=np.array(ball_vel),
    )


def run(state, *actions, params=PARAMS):
    """Step `state` with the home player's `[move, rotate]` actions, one per step."""
    outs = []
    for action in actions:
        state, out = step(state, np.array([[action, (0.0, 0.0)]]), params)
        outs.append(out)
    return state, outs


def test_a_dash_from_rest_accelerates_by_power_times_dash_power_rate():
    h = math.pi / 3
    ahead = np.array([math.cos(h), math.sin(h)])
    state, _ = run(state_of(heading=h), (1.0, 0.0), (1.0, 0.0))
    # cycle 1: accel 100 * 0.006 = 0.6 -> moves 0.6, vel 0.6 * 0.4 = 0.24
    # cycle 2: vel 0.24 + 0.6 = 0.84 -> moves 0.84 (1.44 in all), vel 0.336
    np.testing.assert_allclose(state.pos[0, 0], 1.44 * ahead, atol=1e-12)
    np.testing.assert_allclose(state.vel[0, 0], 0.336 * ahead, atol=1e-12)
    # two dashes of 100, each cycle recovering 45: 8000 - 2 * 55
    np.testing.assert_allclose(state.stamina[0, 0], [7890.0, 1.0, 1.0])
    np.testing.assert_array_equal(state.last_action[0, 0], [1.0, 0.0])


def test_top_speed_is_where_decay_meets_the_dash():
    state, _ = run(state_of(), *[(1.0, 0.0)] * 40)
    # u = 0.4 u + 0.6 at the fixed point: 1 m a cycle, below player_speed_max 1.05
    assert state.vel[0, 0, 0] / M.player_decay == pytest.approx(1.0, abs=1e-9)


def test_a_backward_dash_is_back_dash_rate_of_a_forward_one():
    state, _ = run(state_of(), (-0.5, 0.0))
    # power 50 at direction 180: 50 * 0.006 * 0.7 = 0.21 backwards
    np.testing.assert_allclose(state.pos[0, 0], [-0.21, 0.0], atol=1e-12)
    np.testing.assert_array_equal(state.last_action[0, 0], [-0.5, 0.0])


def test_a_turn_is_divided_by_the_inertia_of_the_speed():
    # speed 0.2: the bridge sends moment 22.918 * (1 + 5 * 0.2) = 45.84, the server divides
    # it back by 2: exactly one turn step, 0.4 rad clockwise
    state, _ = run(state_of(vel=(0.2, 0.0)), (0.0, 1.0))
    assert state.heading[0, 0] == pytest.approx(-0.4, abs=1e-12)
    np.testing.assert_array_equal(state.last_action[0, 0], [0.0, 1.0])
    assert state.owed_turn[0, 0] == 0.0


def test_a_turn_beyond_the_moment_limit_stays_owed():
    # speed 0.5: one step needs 22.918 * 3.5 = 80.2 of moment; rotate 1 three times in a
    # row asks 68.75 degrees: the moment is capped at 180, which turns 180 / 3.5 = 51.43
    state = state_of(vel=(0.5, 0.0))
    state.owed_turn[0, 0] = 2 * TURN_STEP
    state, _ = run(state, (0.0, 1.0))
    assert math.degrees(-state.heading[0, 0]) == pytest.approx(180.0 / 3.5, abs=1e-9)
    assert state.owed_turn[0, 0] == pytest.approx(3 * TURN_STEP - 180.0 / 3.5, abs=1e-9)


def test_half_a_rotate_dashes_first_and_turns_when_a_full_step_is_owed():
    state, _ = run(state_of(), (1.0, 0.5))
    assert state.heading[0, 0] == 0.0
    assert state.pos[0, 0, 0] == pytest.approx(0.6)
    assert state.owed_turn[0, 0] == pytest.approx(TURN_STEP / 2)
    state, _ = run(state, (1.0, 0.5))
    # owed 22.918 at speed 0.24: moment 22.918 * 2.2, turned exactly one step
    assert state.heading[0, 0] == pytest.approx(-0.4, abs=1e-12)
    assert state.owed_turn[0, 0] == 0.0


def test_a_kick_ahead_loses_power_with_the_distance_to_the_ball():
    # the ball 0.5 ahead: gap 0.5 - 0.385 = 0.115 of kickable_margin 0.7;
    # accel 100 * 0.027 * (1 - 0.25 * 0.115 / 0.7) = 2.58911
    state, _ = run(state_of(ball=(0.5, 0.0)), (1.0, 0.0))
    accel = 100 * 0.027 * (1 - 0.25 * 0.115 / 0.7)
    np.testing.assert_allclose(state.ball_pos[0], [0.5 + accel, 0.0], atol=1e-12)
    np.testing.assert_allclose(state.ball_vel[0], [accel * 0.94, 0.0], atol=1e-12)
    np.testing.assert_array_equal(state.pos[0, 0], [0.0, 0.0])  # a kick is the command


def test_a_kick_of_a_ball_at_the_side_goes_ahead_weaker():
    # the ball 1.0 to the left (90 degrees off the body): 1 - 0.25 * 0.5 - 0.25 * 0.615 / 0.7
    state, _ = run(state_of(ball=(0.0, 1.0)), (1.0, 0.0))
    accel = 2.7 * (1 - 0.125 - 0.25 * 0.615 / 0.7)
    np.testing.assert_allclose(state.ball_pos[0], [accel, 1.0], atol=1e-12)


def test_a_kick_aimed_at_the_goal_goes_at_its_centre_whichever_way_the_player_faces():
    # facing +y at (30, 10), the ball 0.5 ahead (the power of the first kick case); the ball
    # leaves towards the goal centre (52.5, 0), 24 degrees right of +x, not along +y
    params = PARAMS.replace(kick_aim="goal")
    start = state_of(player=(30.0, 10.0), heading=math.pi / 2, ball=(30.0, 10.5), params=params)
    state, _ = run(start, (1.0, 0.0), params=params)
    accel = 100 * 0.027 * (1 - 0.25 * 0.115 / 0.7)
    to_goal = np.array([22.5, -10.0]) / math.hypot(22.5, 10.0)
    np.testing.assert_allclose(state.ball_vel[0], accel * 0.94 * to_goal, atol=1e-12)
    np.testing.assert_allclose(state.ball_pos[0], [30.0, 10.5] + accel * to_goal, atol=1e-12)
    # the away team attacks -x: a player there kicks at (-52.5, 0)
    away = make_state(params, pos=np.array([FAR, (-30.0, 10.0)]), ball_pos=np.array([-30, 10.5]),
                      heading=np.array([0.0, math.pi / 2]))  # fmt: skip
    away, _ = step(away, np.array([[(0.0, 0.0), (1.0, 0.0)]]), params)
    np.testing.assert_allclose(away.ball_vel[0], accel * 0.94 * to_goal * [-1, 1], atol=1e-12)


def test_a_ball_just_out_of_reach_is_not_kicked_and_the_player_dashes():
    state, _ = run(state_of(ball=(1.09, 0.0)), (1.0, 0.0))
    np.testing.assert_array_equal(state.ball_vel[0], [0.0, 0.0])
    assert state.pos[0, 0, 0] == pytest.approx(0.6)


def test_a_rolling_ball_moves_then_decays():
    state, _ = run(state_of(ball=(0.0, 20.0), ball_vel=(2.0, -1.0)), (0.0, 0.0), (0.0, 0.0))
    # 2 cycles: moves (2, -1) then (1.88, -0.94); left with 0.94^2 of it
    np.testing.assert_allclose(state.ball_pos[0], [3.88, 18.06], atol=1e-12)
    np.testing.assert_allclose(state.ball_vel[0], [2.0 * 0.8836, -0.8836], atol=1e-12)


def test_colliding_players_are_pushed_apart_and_bounce_back():
    params = EnvParams.rcss(1, shaping=False, rcss_noise=0.0)
    pos, heading = np.array([(0.0, 0.0), (0.7, 0.0)]), np.array([0.0, math.pi])
    state = make_state(params, pos=pos, heading=heading, ball_pos=np.array([20.0, 20.0]))
    state, _ = step(state, np.array([[(1.0, 0.0), (1.0, 0.0)]]), params)
    # both dash 0.6 towards each other and pass: 0.6 and 0.1, 0.5 apart < 0.6, pushed to
    # 0.3 (+ EPS) each side of the midpoint 0.35; velocities +-0.24 turned to -+0.024
    np.testing.assert_allclose(state.pos[0, :, 0], [0.65, 0.05], atol=1e-9)
    np.testing.assert_allclose(state.vel[0, :, 0], [-0.024, 0.024], atol=1e-12)


def test_a_ball_into_the_goal_mouth_is_a_goal_and_restarts_play():
    params = EnvParams.rcss(1, shaping=False, rcss_noise=0.0, ball_spawn="centre")
    state = state_of(ball=(52.0, 3.0), ball_vel=(1.0, 0.0), params=params)
    state, (out,) = run(state, (0.0, 0.0), params=params)
    assert out.goals[0].tolist() == [1, 0]
    assert state.score[0].tolist() == [1, 0]
    np.testing.assert_array_equal(state.ball_pos[0], [0.0, 0.0])  # the kick-off


def test_a_ball_beside_the_goal_goes_back_in_reflected_and_damped():
    state, (out,) = run(state_of(ball=(52.0, 10.0), ball_vel=(1.0, 0.5)), (0.0, 0.0))
    # moves to (53, 10.5): out (x > 52.585, not within 7.07 of the centre): back at 51.5,
    # its last move (1, 0.5) reflected in x and damped: (-0.6, 0.3)
    assert out.goals.sum() == 0
    np.testing.assert_allclose(state.ball_pos[0], [51.5, 10.5], atol=1e-12)
    np.testing.assert_allclose(state.ball_vel[0], [-0.6, 0.3], atol=1e-12)


def stamina_reference(cycles: int) -> np.ndarray:
    """The server's updateStamina after `cycles` dashes of 100, as a plain loop."""
    stamina, effort, recovery = 8000.0, 1.0, 1.0
    for _ in range(cycles):
        stamina = max(0.0, stamina - min(100.0, stamina + 50.0))
        if stamina <= 2400.0 and recovery > 0.5:
            recovery = max(recovery - 0.002, 0.5)
        if stamina <= 2400.0 and effort > 0.6:
            effort = max(effort - 0.005, 0.6)
        if stamina >= 4800.0 and effort < 1.0:
            effort = min(effort + 0.01, 1.0)
        stamina = min(stamina + recovery * 45.0, 8000.0)
    return np.array([stamina, effort, recovery])


def test_stamina_runs_down_after_a_hundred_full_dashes():
    params = PARAMS.replace(episode_length=1000)
    state = state_of(heading=math.pi / 2, player=(0.0, -30.0), params=params)
    for _ in range(150):
        state, _ = run(state, (1.0, 0.0), params=params)
        state.pos[0, 0] = (0.0, -30.0)  # keep it running on the spot
    np.testing.assert_allclose(state.stamina[0, 0], stamina_reference(150), rtol=1e-12)
    assert state.stamina[0, 0, 1] < 1.0  # tired: effort has fallen


def test_observations_are_in_the_bridges_units():
    state = state_of(player=(21.0, -17.0), heading=0.0, vel=(0.42, 0.0), ball=(31.5, -17.0),
                     ball_vel=(1.5, 0.0))  # fmt: skip
    obs, glob = observe(state, PARAMS, 0)
    np.testing.assert_allclose(obs[SELF][0, 0, :2], [21.0 / 52.5, -17.0 / 34.0])
    np.testing.assert_allclose(obs[BALL][0, 0], [1.0, 10.5 / 52.5, 0.0, 0.5, 0.0], atol=1e-7)
    # a player's velocity feature is its last displacement (0.42 / 0.4) over 1.05
    np.testing.assert_allclose(glob[G_TEAM][0, 0, 4], 1.0, atol=1e-7)


@pytest.mark.parametrize("kick_aim", ["ahead", "goal"])
def test_the_server_physics_is_symmetric_under_swapping_the_teams(kick_aim):
    params = EnvParams.rcss(2, rcss_noise=0.0, kick_aim=kick_aim)
    rng = np.random.default_rng(0)
    pos, heading, vel = (
        rng.uniform(-3, 3, (4, 2)),
        rng.uniform(-3, 3, 4),
        rng.uniform(-0.3, 0.3, (4, 2)),
    )
    state = make_state(params, pos=pos, heading=heading, ball_pos=np.array([0.5, 0.2]), vel=vel)
    actions = rng.uniform(-1, 1, (1, 4, 2))
    swapped, swapped_params = mirror(state, params)
    after, out = step(state, actions, params)
    after_swapped, out_swapped = step(swapped, actions[:, [2, 3, 0, 1]], swapped_params)
    expected, _ = mirror(after, params)
    for name in ("pos", "vel", "ball_pos", "ball_vel", "stamina", "owed_turn"):
        np.testing.assert_allclose(getattr(after_swapped, name), getattr(expected, name),
                                   atol=1e-9, err_msg=name)  # fmt: skip
    np.testing.assert_allclose(out_swapped.rewards, out.rewards[:, [2, 3, 0, 1]], atol=1e-6)


def test_noise_draws_are_per_game_so_a_game_plays_the_same_in_any_batch():
    params = EnvParams.rcss(2)
    state = reset(params, num_games=5, seed=3)
    actions = np.random.default_rng(1).uniform(-1, 1, (30, 5, 4, 2))
    alone = state.take([3])
    for a in actions:
        state, _ = step(state, a, params)
        alone, _ = step(alone, a[[3]], params)
    np.testing.assert_array_equal(state.pos[3], alone.pos[0])
    np.testing.assert_array_equal(state.ball_pos[3], alone.ball_pos[0])


def test_noise_moves_a_dashing_player_off_its_line_by_at_most_player_rand():
    params = PARAMS.replace(rcss_noise=1.0)
    state, _ = run(state_of(params=params), (1.0, 0.0), params=params)
    # |noise| <= 0.1 * 0.6 added to the 0.6 move
    assert np.linalg.norm(state.pos[0, 0] - [0.6, 0.0]) <= 0.06 + 1e-12
    assert not np.array_equal(state.pos[0, 0], [0.6, 0.0])


def test_commands_play_as_the_simple_actions_they_stand_for():
    state = state_of(ball=(0.5, 0.3), vel=(0.1, 0.0))
    simple, _ = run(state, (1.0, 0.0))  # kickable: a kick of 100 ahead
    commands = np.zeros((1, 2, 3))
    commands[0, 0] = (KICK, 100.0, 0.0)
    commands[0, 1] = (NONE, 0.0, 0.0)
    given = state.copy()
    outs = [np.empty((1, 2), np.float32), np.empty((1, 2), np.int64), np.empty(1, bool),
            np.empty((1, 2), np.int64)]  # fmt: skip
    code = command_step_kernel(given.arrays(), FORMATION_11, kernel_params(PARAMS), commands,
                               True, *outs)  # fmt: skip
    assert code == -1
    np.testing.assert_array_equal(given.ball_pos, simple.ball_pos)
    # a dash 90 degrees off the body (to the right, clockwise): side_dash_rate 0.4
    commands[0, 0] = (DASH, 100.0, 90.0)
    given = state_of()
    command_step_kernel(given.arrays(), FORMATION_11, kernel_params(PARAMS), commands, True,
                        *outs)  # fmt: skip
    np.testing.assert_allclose(given.pos[0, 0], [0.0, -0.24], atol=1e-12)
    commands[0, 0] = (TURN, 90.0, 0.0)
    given = state_of()
    command_step_kernel(given.arrays(), FORMATION_11, kernel_params(PARAMS), commands, True,
                        *outs)  # fmt: skip
    assert given.heading[0, 0] == pytest.approx(-math.pi / 2)


def test_physics_rcss_needs_the_servers_pitch():
    with pytest.raises(ValueError, match="physics 'rcss' plays on the server's pitch"):
        EnvParams(team_sizes=(2, 2), physics="rcss")


def test_a_kick_aimed_at_the_goal_needs_the_servers_physics():
    with pytest.raises(ValueError, match="kick_aim 'goal' aims the server's kick command"):
        EnvParams.for_team_size(2, kick_aim="goal")
    with pytest.raises(ValueError, match="kick_aim must be one of"):
        EnvParams.rcss(2, kick_aim="post")
