"""Hand-worked physics cases, each against a rule of the paper's environment (the table in
README.md, "The simulator"; one helper per rule in `football_env.kernels`).

Every case is a 1v1 game with the away player parked far from the ball, zero actions unless
stated, and shaping off unless the reward is the subject.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from football_env import EnvParams, make_state, step

PARAMS = EnvParams.for_team_size(1, shaping=False, ball_spawn="centre")
FAR = (-40.0, -30.0)  # the away player's parking spot, far from every ball below


def one_step(
    ball_pos: tuple[float, float],
    ball_vel: tuple[float, float] = (0.0, 0.0),
    player: tuple[float, float] = (0.0, 0.0),
    heading: float = 0.0,
    action: tuple[float, float] = (0.0, 0.0),
    params: EnvParams = PARAMS,
):
    state = make_state(
        params,
        pos=np.array([player, FAR]),
        heading=np.array([heading, 0.0]),
        ball_pos=np.array(ball_pos),
        ball_vel=np.array(ball_vel),
    )
    actions = np.array([[action, (0.0, 0.0)]])
    return step(state, actions, params)


def test_leg_kick_sends_the_ball_along_the_heading_with_speed_4():
    h = math.pi / 6
    forward, left = np.array([math.cos(h), math.sin(h)]), np.array([-math.sin(h), math.cos(h)])
    # The ball is 2.5 along the leg and 0.5 in front of the leg line: distance 2.55 < 4 and
    # |offset . heading| = 0.5 <= 1, so the leg kicks; 2.55 > 2, so the body does not push.
    ball = 2.5 * left + 0.5 * forward
    state, out = one_step(ball_pos=tuple(ball), heading=h)
    # velocity 4 * forward moves the ball by exactly that, then friction leaves 3.6 * forward.
    np.testing.assert_allclose(state.ball_pos[0], ball + 4.0 * forward, atol=1e-12)
    np.testing.assert_allclose(state.ball_vel[0], 3.6 * forward, atol=1e-12)
    assert out.goals.sum() == 0


def test_ball_outside_the_leg_band_is_not_kicked():
    # 2.5 straight ahead: distance < 4 but 2.5 from the leg line, and beyond body contact.
    state, _ = one_step(ball_pos=(2.5, 0.0))
    np.testing.assert_array_equal(state.ball_pos[0], [2.5, 0.0])
    np.testing.assert_array_equal(state.ball_vel[0], [0.0, 0.0])


def test_body_touch_pushes_the_ball_away_by_0_6():
    # Ball 1.5 ahead: body contact (< 2); 1.5 from the leg line (> 1), so no kick.
    # push = 0.6 * 1.5 / (1.5 + 1e-4) along +x.
    state, _ = one_step(ball_pos=(1.5, 0.0))
    push = 0.6 * 1.5 / 1.5001
    np.testing.assert_allclose(state.ball_pos[0], [1.5 + push, 0.0], atol=1e-12)
    np.testing.assert_allclose(state.ball_vel[0], [0.9 * push, 0.0], atol=1e-12)


def test_body_push_and_leg_kick_add_up():
    # Ball 0.5 ahead: push 0.6 * 0.5/0.5001 and kick 4, both along +x.
    state, _ = one_step(ball_pos=(0.5, 0.0))
    speed = 0.6 * 0.5 / 0.5001 + 4.0
    np.testing.assert_allclose(state.ball_pos[0], [0.5 + speed, 0.0], atol=1e-12)


def test_speed_cap_holds():
    # Moving at 4.5 along +x and kicked by 4 along +x: 8.5, capped to 5.
    state, _ = one_step(ball_pos=(0.0, 2.0), ball_vel=(4.5, 0.0))
    np.testing.assert_allclose(state.ball_pos[0], [5.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(state.ball_vel[0], [4.5, 0.0], atol=1e-12)
    # The cap keeps the direction: (3, 4) + kick (4, 0) = (7, 4), |.| = sqrt(65) -> 5.
    state, _ = one_step(ball_pos=(0.0, 2.0), ball_vel=(3.0, 4.0))
    np.testing.assert_allclose(state.ball_pos[0] - [0.0, 2.0], np.array([7.0, 4.0]) * 5 / 65**0.5)


def test_friction_and_stop_speed():
    state, _ = one_step(ball_pos=(20.0, 0.0), ball_vel=(1.0, 0.0))
    np.testing.assert_allclose(state.ball_vel[0], [0.9, 0.0])
    # 0.011 * 0.9 = 0.0099 < 0.01: the ball stops (after moving by 0.011).
    state, _ = one_step(ball_pos=(20.0, 0.0), ball_vel=(0.011, 0.0))
    np.testing.assert_array_equal(state.ball_vel[0], [0.0, 0.0])
    np.testing.assert_allclose(state.ball_pos[0], [20.011, 0.0])


def test_sideline_bounce_reflects_and_damps():
    # (0, 34) + (1, 3) = (1, 37); friction -> (0.9, 2.7); past y = 35: clamp, reflect vy,
    # damp both by 0.6 -> (0.54, -1.62).
    state, out = one_step(ball_pos=(0.0, 34.0), ball_vel=(1.0, 3.0))
    np.testing.assert_allclose(state.ball_pos[0], [1.0, 35.0], atol=1e-12)
    np.testing.assert_allclose(state.ball_vel[0], [0.54, -1.62], atol=1e-12)
    assert out.goals.sum() == 0


def test_end_line_outside_the_mouth_bounces():
    # (49, 25) + (3, 0) = (52, 25): |y| = 25 > 20, no goal; clamp x to 50, vx = -2.7 * 0.6.
    state, out = one_step(ball_pos=(49.0, 25.0), ball_vel=(3.0, 0.0))
    np.testing.assert_allclose(state.ball_pos[0], [50.0, 25.0], atol=1e-12)
    np.testing.assert_allclose(state.ball_vel[0], [-1.62, 0.0], atol=1e-12)
    assert out.goals.sum() == 0
    assert state.score[0].tolist() == [0, 0]


def test_corner_damps_by_0_36():
    # (49, 34) + (3, 3) = (52, 37); friction (2.7, 2.7); end line: (-1.62, 1.62);
    # sideline: (-0.972, -0.972) = 0.36 of (2.7, 2.7) in each component, both reflected.
    state, _ = one_step(ball_pos=(49.0, 34.0), ball_vel=(3.0, 3.0))
    np.testing.assert_allclose(state.ball_pos[0], [50.0, 35.0], atol=1e-12)
    np.testing.assert_allclose(state.ball_vel[0], [-0.972, -0.972], atol=1e-12)


@pytest.mark.parametrize(
    ("ball", "vel", "scorer"),
    [((49.0, 10.0), (3.0, 0.0), 0), ((-49.0, -20.0), (-3.0, 0.0), 1), ((48.0, 0.0), (5, 0), 0)],
)
def test_ball_inside_the_mouth_scores_and_play_restarts(ball, vel, scorer):
    state, out = one_step(ball_pos=ball, ball_vel=vel)
    expected = [1, 0] if scorer == 0 else [0, 1]
    assert out.goals[0].tolist() == expected
    assert state.score[0].tolist() == expected
    # Goal +1 to the scorer, -1 to the other side (shaping off).
    np.testing.assert_allclose(out.rewards[0], [1.0, -1.0] if scorer == 0 else [-1.0, 1.0])
    # Restart: ball at the centre at rest, players at fresh kick-off spots in their own half.
    np.testing.assert_array_equal(state.ball_pos[0], [0.0, 0.0])
    np.testing.assert_array_equal(state.ball_vel[0], [0.0, 0.0])
    np.testing.assert_array_equal(state.pos[0], state.start_pos[0])
    assert state.pos[0, 0, 0] <= 0.0 <= state.pos[0, 1, 0]
    assert state.t[0] == 1  # the clock runs on


def test_ball_exactly_on_the_post_line_scores():
    # |y| <= 20 counts: y = 20 exactly is inside the mouth.
    _, out = one_step(ball_pos=(49.0, 20.0), ball_vel=(2.0, 0.0))
    assert out.goals[0].tolist() == [1, 0]


def test_player_turns_clockwise_then_moves_along_the_new_heading():
    state, _ = one_step(ball_pos=(30.0, 30.0), heading=0.0, action=(1.0, 1.0))
    # rotate +1 turns clockwise: heading 0 - 0.4; then 2 units along it.
    assert state.heading[0, 0] == pytest.approx(-0.4)
    np.testing.assert_allclose(state.pos[0, 0], [2 * math.cos(-0.4), 2 * math.sin(-0.4)])
    np.testing.assert_allclose(state.vel[0, 0], state.pos[0, 0])
    np.testing.assert_array_equal(state.last_action[0, 0], [1.0, 1.0])


def test_players_are_clipped_to_the_pitch_and_pass_through_each_other():
    state, _ = one_step(ball_pos=(30.0, 30.0), player=(49.5, 0.0), action=(1.0, 0.0))
    np.testing.assert_allclose(state.pos[0, 0], [50.0, 0.0])
    np.testing.assert_allclose(state.vel[0, 0], [0.5, 0.0])
    # Two players on the same spot both move freely: no player-player contact exists.
    params = EnvParams.for_team_size(1, shaping=False)
    same = make_state(params, pos=np.zeros((2, 2)), heading=np.zeros(2), ball_pos=(30, 30))
    nxt, _ = step(same, np.array([[[1.0, 0.0], [-1.0, 0.0]]]), params)
    np.testing.assert_allclose(nxt.pos[0], [[2.0, 0.0], [-2.0, 0.0]])


def test_actions_are_clipped_to_unit_range():
    state, _ = one_step(ball_pos=(30.0, 30.0), action=(3.0, 0.0))
    np.testing.assert_allclose(state.pos[0, 0], [2.0, 0.0])


def test_shaping_reward_terms():
    params = PARAMS.replace(shaping=True)
    # Home runs 2 units straight at the ball at (10, 0): a = 2, reward 0.05 * 2.
    _, out = one_step(ball_pos=(10.0, 0.0), action=(1.0, 0.0), params=params)
    np.testing.assert_allclose(out.rewards[0], [0.1, 0.0], atol=1e-7)
    # The ball rolls at (1, 0) from (10, 0): towards the away goal for home (b = +1), away
    # from it for away (b = -1); nobody moves: rewards +-0.1 * 1.
    _, out = one_step(ball_pos=(10.0, 0.0), ball_vel=(1.0, 0.0), params=params)
    np.testing.assert_allclose(out.rewards[0], [0.1, -0.1], atol=1e-7)
    # Weights come from the params.
    heavy = params.replace(ball_reward_weight=0.5, player_reward_weight=0.0)
    _, out = one_step(ball_pos=(10.0, 0.0), ball_vel=(1.0, 0.0), action=(1, 0), params=heavy)
    np.testing.assert_allclose(out.rewards[0], [0.5, -0.5], atol=1e-7)


def test_episode_ends_after_400_steps_and_restarts():
    params = EnvParams.for_team_size(2)
    state = make_state(
        params,
        pos=np.array([(-10.0, 0), (-20, 5), (10, 0), (20, 5)]),
        heading=np.zeros(4),
        ball_pos=(49.0, 0.0),
        ball_vel=(3.0, 0.0),
        t=398,
    )
    zeros = np.zeros((1, 4, 2))
    state, out = step(state, zeros, params)  # goal at step 399
    assert not out.done[0]
    assert state.score[0].tolist() == [1, 0]
    state, out = step(state, zeros, params)
    assert out.done[0]
    assert out.final_score[0].tolist() == [1, 0]
    assert out.outcome[0].tolist() == [1.0, 0.0]
    assert state.t[0] == 0
    assert state.score[0].tolist() == [0, 0]
    # Without auto-reset the finished episode stays in the state.
    state = make_state(params, pos=np.zeros((4, 2)), heading=np.zeros(4), ball_pos=(0, 0), t=399)
    state, out = step(state, zeros, params, auto_reset=False)
    assert out.done[0]
    assert state.t[0] == 400


def test_step_is_pure_unless_inplace():
    params = EnvParams.for_team_size(2)
    state = make_state(params, pos=np.zeros((4, 2)), heading=np.zeros(4), ball_pos=(0.5, 0))
    before = state.copy()
    nxt, _ = step(state, np.ones((1, 4, 2)), params)
    for name in ("pos", "heading", "ball_pos", "ball_vel", "t", "rng_counter"):
        np.testing.assert_array_equal(getattr(state, name), getattr(before, name))
    assert not np.array_equal(nxt.pos, state.pos)
    same, _ = step(state, np.ones((1, 4, 2)), params, inplace=True)
    assert same is state
    np.testing.assert_array_equal(same.pos, nxt.pos)
