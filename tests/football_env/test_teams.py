"""Handcrafted teams: ball memory, hand-built scenes stepped through the env, and the
strength ordering teamwork > naive > random over batches of 11v11 games (the geometry they
are built from is tested in test_steering.py)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from football_env import AWAY, HOME, EnvParams, make_state, mirror, observe, reset, step
from football_env.teams import TEAM_REGISTRY, BallMemory, NaiveTeam, TeamworkTeam, View, make_team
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


# What the players know.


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


@pytest.mark.parametrize(
    ("ball", "action"),
    [((10.0, 0.0), (1.0, 0.0)),  # ahead: full speed
     ((10.0, 1.0), (1.0, -math.atan2(1, 10) / 0.4)),  # 5.7° left, within 10°: runs, turns
     ((10.0, 10.0), (0.0, -1.0)),  # 45° left: turns a full step on the spot
     ((10.0, -3.0), (0.0, math.atan2(3, 10) / 0.4)),  # 16.7° right: turns it at once
     ((-10.0, 0.0), (0.0, 1.0))],  # behind, out of sight: searches clockwise
)  # fmt: skip
def test_chaser_turns_to_the_ball_then_runs_at_it(ball, action):
    got, _ = home_action("chaser", (0.0, 0.0), 0.0, ball)
    np.testing.assert_allclose(got, action, atol=1e-5)


def test_chaser_with_kicks_at_the_goal_scores_in_the_servers_physics():
    # physics="rcss", kick_aim="goal": the rcss_naive rule scores about 3 goals a game
    # against random (0.2 with kicks ahead); 20 games, the chaser at home
    results = {}
    for aim in ("ahead", "goal"):
        params = EnvParams.rcss(2, kick_aim=aim, spawn="random", shaping=False)
        env = VectorFootballEnv(num_games=20, params=params, seed=0)
        teams = [make_team("chaser", params, HOME), make_team("random", params, AWAY)]
        out = env.reset()
        while not out.done.all():
            out = env.step(*(team.act(out.obs[side]) for side, team in enumerate(teams)))
        results[aim] = out.final_score.mean(axis=0)
    assert results["goal"][0] >= 2.0 > 1.0 >= results["ahead"][0]
    assert results["goal"][1] <= 0.1


@pytest.mark.parametrize("name", ["naive", "teamwork", "chaser"])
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
