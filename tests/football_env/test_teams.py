"""Handcrafted teams: worked geometry, hand-built scenes stepped through the env, and the
strength ordering teamwork > naive > random over batches of 11v11 games."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from football_env import AWAY, HOME, EnvParams, make_state, mirror, observe, reset, step
from football_env.teams import (
    TEAM_REGISTRY,
    BallMemory,
    NaiveTeam,
    TeamworkTeam,
    View,
    approach_point,
    defender_count,
    defender_spots,
    ego_to_world,
    kick_guard,
    make_team,
    predict_ball,
    segment_distance,
    steer,
    world_to_ego,
)
from football_env.vector_env import VectorFootballEnv

P = EnvParams()  # turn 0.4 rad, move 2, radius 1, legs 3, friction 0.9
ONE = EnvParams.for_team_size(1, ball_spawn="centre")
PARK = (40.0, -30.0)  # the away player's spot, far from every ball below


def home_action(name: str, player, heading: float, ball, ball_vel=(0.0, 0.0), **options):
    """The 1v1 home player's action from `name` in a hand-built scene, and the scene."""
    state = make_state(
        ONE,
        pos=np.array([player, PARK]),
        heading=np.array([heading, 0.0]),
        ball_pos=np.array(ball),
        ball_vel=np.array(ball_vel),
    )
    obs, _ = observe(state, ONE, HOME)
    return make_team(name, ONE, HOME, **options).act(obs)[0, 0], state


# Geometry, worked by hand.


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


def test_ball_memory_rolls_a_lost_ball_on_and_forgets_it():
    obs, _ = observe(
        make_state(ONE, pos=np.array([(0.0, 0.0), PARK]), heading=np.zeros(2),
                   ball_pos=(10.0, 0.0), ball_vel=(1.0, 0.0)),
        ONE, HOME,
    )  # fmt: skip
    seen = View.read(obs)
    unseen = View.read({k: v.copy() for k, v in obs.items()} | {"ball": np.zeros((1, 1, 5))})
    memory = BallMemory(steps=2, friction=0.9)
    memory.update(seen)
    first = memory.update(unseen)  # rolled on one step: (10 + 1, 0), velocity 0.9
    np.testing.assert_allclose(first.ball[0, 0], [11.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(first.ball_vel[0, 0], [0.9, 0.0], atol=1e-6)
    assert first.knows_ball[0, 0]
    assert memory.update(unseen).knows_ball[0, 0]
    assert not memory.update(unseen).knows_ball[0, 0]  # the third step out of sight
    memory.update(seen)
    kickoff = replace(unseen, start=unseen.start + 1.0)  # a new play: fresh start spots
    assert not memory.update(kickoff).knows_ball[0, 0]


# Hand-built scenes.


@pytest.mark.parametrize(("ball_y", "sign"), [(10.0, -1.0), (-10.0, 1.0)])
def test_naive_turns_towards_a_visible_ball(ball_y, sign):
    # Ball at (10, +-10), seen at 45°: the player heads for the spot 5.5 behind it
    # (4.5, +-10), 66° off, so it turns a full step that way (anticlockwise: rotate -1).
    (move, rotate), _ = home_action("naive", (0.0, 0.0), 0.0, (10.0, ball_y))
    assert rotate == sign
    assert move == pytest.approx(math.cos(math.atan2(10.0, 4.5) - 0.4), abs=1e-5)


def test_naive_runs_straight_at_a_ball_it_faces():
    (move, rotate), _ = home_action("naive", (-20.0, 0.0), 0.0, (0.0, 0.0))
    assert (move, rotate) == (pytest.approx(1.0), pytest.approx(0.0, abs=1e-6))


def test_naive_searches_on_the_spot_when_the_ball_is_behind():
    (move, rotate), _ = home_action("naive", (0.0, 0.0), 0.0, (-10.0, 0.0))
    assert (move, rotate) == (0.0, 1.0)


def test_naive_facing_the_goal_kicks_the_ball_goalwards():
    # Ball 2.5 ahead on the way to the goal: the player runs (move 1), ends 0.5 behind the
    # ball: inside the leg band (0.5 <= 1) and body contact (< 2), so the ball gets
    # 4 + 0.6 * 0.5 / 0.5001 = 4.59988 along +x, then friction: 4.13989.
    action, state = home_action("naive", (20.0, 0.0), 0.0, (22.5, 0.0))
    np.testing.assert_allclose(action, [1.0, 0.0], atol=1e-6)
    nxt, _ = step(state, np.array([[action, (0.0, 0.0)]]), ONE)
    assert nxt.ball_vel[0, 0] == pytest.approx(0.9 * (4.0 + 0.6 * 0.5 / 0.5001), rel=1e-5)
    assert nxt.ball_vel[0, 1] == pytest.approx(0.0, abs=1e-9)


def test_naive_away_player_kicks_towards_the_home_goal():
    # The scene above seen from the other side: the away team attacks -x.
    state = make_state(
        ONE, pos=np.array([PARK, (-20.0, 0.0)]), heading=np.array([0.0, math.pi]),
        ball_pos=(-22.5, 0.0),
    )  # fmt: skip
    obs, _ = observe(state, ONE, AWAY)
    action = make_team("naive", ONE, AWAY).act(obs)
    nxt, _ = step(state, np.concatenate([np.zeros((1, 1, 2)), action], axis=1), ONE)
    assert nxt.ball_vel[0, 0] < -4.0


@pytest.mark.parametrize("name", ["naive", "teamwork"])
def test_bots_play_either_side_alike(name):
    # Home's actions in a state equal away's actions in the mirrored state.
    params = EnvParams(team_sizes=(5, 5))
    state = reset(params, num_games=8, seed=3)
    rng = np.random.default_rng(0)
    for _ in range(20):
        state, _ = step(state, rng.uniform(-1, 1, (8, 10, 2)), params)
    mirrored, mparams = mirror(state, params)
    home = make_team(name, params, HOME).act(observe(state, params, HOME)[0])
    away = make_team(name, mparams, AWAY).act(observe(mirrored, mparams, AWAY)[0])
    np.testing.assert_allclose(home, away, atol=1e-4)


def test_teamwork_defenders_hold_their_spots_while_the_ball_is_far():
    params = EnvParams.for_team_size(11)
    team = TeamworkTeam(params, HOME)
    spots = team.spots  # [5, 2]: keeper and four on the semicircle
    rng = np.random.default_rng(1)
    pos = np.concatenate([spots + rng.uniform(-4, 4, spots.shape), np.full((6, 2), -15.0)])
    pos = np.concatenate([pos, np.tile([[45.0, 30.0]], (11, 1))])
    state = make_state(params, pos=pos, heading=rng.uniform(-3, 3, 22), ball_pos=(40.0, 0.0))
    for _ in range(15):
        home = team.act(observe(state, params, HOME)[0])
        state, _ = step(state, np.concatenate([home, np.zeros((1, 11, 2))], axis=1), params)
    # Back on their spots (within a step) and facing the ball, upfield.
    assert np.linalg.norm(state.pos[0, :5] - spots, axis=-1).max() < 2.0
    assert np.cos(state.heading[0, :5]).min() > 0.9


def test_teamwork_defender_clears_a_near_ball_towards_the_nearer_sideline():
    params = EnvParams.for_team_size(2)
    team = TeamworkTeam(params, HOME)  # shirt 0 defends from (-32, 0)
    pos = np.array([team.spots[0], (30.0, 0.0), (45.0, 30.0), (45.0, -30.0)])
    state = make_state(params, pos=pos, heading=np.zeros(4), ball_pos=(-25.0, 8.0))
    for _ in range(12):
        home = team.act(observe(state, params, HOME)[0])
        state, _ = step(state, np.concatenate([home, np.zeros((1, 2, 2))], axis=1), params)
    vx, vy = state.ball_vel[0]
    assert vx > 0.0
    assert vy > 0.0  # towards the sideline at y = +35
    assert state.ball_pos[0, 1] > 8.0


# Contracts.


@pytest.mark.parametrize("name", list(TEAM_REGISTRY))
@pytest.mark.parametrize("sizes", [(1, 1), (2, 5), (5, 2), (11, 11)])
def test_actions_have_the_team_shape_and_range(name, sizes):
    params = EnvParams(team_sizes=sizes)
    env = VectorFootballEnv(num_games=6, params=params, seed=2)
    teams = [make_team(name, params, side, seed=1) for side in (HOME, AWAY)]
    out = env.reset()
    for _ in range(40):
        actions = [teams[side].act(out.obs[side]) for side in (HOME, AWAY)]
        for side, act in enumerate(actions):
            assert act.shape == (6, sizes[side], 2)
            assert act.dtype == np.float32
            assert np.isfinite(act).all()
            assert np.abs(act).max() <= 1.0
        out = env.step(*actions)


def test_random_is_reproducible_by_seed():
    params = EnvParams.for_team_size(3)
    obs, _ = observe(reset(params, 4, seed=0), params, HOME)
    a, b = make_team("random", params, HOME, seed=5), make_team("random", params, HOME, seed=5)
    first = a.act(obs)
    np.testing.assert_array_equal(first, b.act(obs))
    assert not np.array_equal(first, make_team("random", params, HOME, seed=6).act(obs))
    assert not np.array_equal(first, make_team("random", params, AWAY, seed=5).act(obs))
    a.reset()
    np.testing.assert_array_equal(a.act(obs), first)


def test_unknown_team_names_the_valid_ones():
    with pytest.raises(ValueError, match="valid names: random, naive, teamwork"):
        make_team("expert", P, HOME)


def test_team_rejects_observations_of_another_team_size():
    params = EnvParams(team_sizes=(2, 3))
    obs, _ = observe(reset(params, 2), params, AWAY)
    with pytest.raises(ValueError, match="3 players per game, the team has 2"):
        NaiveTeam(params, HOME).act(obs)


def test_options_reach_the_team_and_are_checked():
    params = EnvParams.for_team_size(4)
    team = make_team("teamwork", params, AWAY, clear_distance=12.5, defenders=3)
    assert isinstance(team, TeamworkTeam)
    assert (team.clear_distance, team.spots.shape) == (12.5, (3, 2))
    with pytest.raises(ValueError, match=r"defenders must be in 0\.\.4"):
        make_team("teamwork", params, AWAY, defenders=5)


def test_teamwork_with_one_player_plays_naive():
    action, _ = home_action("teamwork", (-20.0, 0.0), 0.0, (0.0, 0.0))
    np.testing.assert_allclose(action, home_action("naive", (-20.0, 0.0), 0.0, (0.0, 0.0))[0])


# The ordering: 200 11v11 games per matchup, each side home in half of them.


def match(a: str, b: str, *, num_games: int = 200, seed: int = 0) -> tuple[float, float, float]:
    """A's mean outcome and the mean goals of A and B over `num_games` 400-step games."""
    params = EnvParams.for_team_size(11)
    env = VectorFootballEnv(num_games=num_games, params=params, seed=seed)
    half = num_games // 2  # A is home in games [:half], away in [half:]
    first = [make_team(a, params, HOME, seed=seed), make_team(b, params, AWAY, seed=seed)]
    second = [make_team(b, params, HOME, seed=seed), make_team(a, params, AWAY, seed=seed)]
    out = env.reset()
    for _ in range(params.episode_length):
        sides = [
            np.concatenate(
                [
                    first[side].act({k: v[:half] for k, v in out.obs[side].items()}),
                    second[side].act({k: v[half:] for k, v in out.obs[side].items()}),
                ]
            )
            for side in (HOME, AWAY)
        ]
        out = env.step(*sides)
    assert out.done.all()
    own = np.r_[out.final_score[:half, 0], out.final_score[half:, 1]]
    other = np.r_[out.final_score[:half, 1], out.final_score[half:, 0]]
    result = np.r_[out.outcome[:half, 0], out.outcome[half:, 1]]
    return float(result.mean()), float(own.mean()), float(other.mean())


@pytest.mark.parametrize(
    ("stronger", "weaker", "at_least"),
    [("teamwork", "naive", 0.75), ("naive", "random", 0.95), ("teamwork", "random", 0.95)],
)
def test_strength_ordering(stronger, weaker, at_least):
    # Measured with seed 0 (see the module's report): teamwork-naive 0.88, naive-random and
    # teamwork-random 1.0; the bounds leave a wide margin for changes elsewhere.
    result, scored, conceded = match(stronger, weaker)
    assert result >= at_least
    assert scored > conceded + 1.0
