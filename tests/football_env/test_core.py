"""The batched core: batch == singles, seeding, spawning, auto-reset, input errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from football_env import EnvParams, core, kernels, reset, step
from football_env.params import FORMATION_11

STATE_FIELDS = ("pos", "heading", "vel", "start_pos", "ball_pos", "ball_vel", "score", "t")


def assert_states_equal(a, b):
    for field in dataclasses.fields(a):
        np.testing.assert_array_equal(
            getattr(a, field.name), getattr(b, field.name), err_msg=field.name
        )


@pytest.mark.parametrize("sizes", [(11, 11), (2, 1)])
def test_batched_games_equal_single_games_step_for_step(sizes):
    # 420 steps cross an episode end (auto-reset draws fresh kick-offs), and two games start
    # with the ball rolling into a goal, so goal restarts draw from the streams too.
    params = EnvParams(team_sizes=sizes, ball_spawn="random")
    num_games, p = 6, params.num_players
    batch = reset(params, num_games, seed=3)
    batch.ball_pos[:2] = [(48.0, 0.0), (-48.0, 5.0)]
    batch.ball_vel[:2] = [(5.0, 0.0), (-5.0, 0.0)]
    singles = [batch.take([b]) for b in range(num_games)]
    rng = np.random.default_rng(0)
    goals = 0
    for _ in range(420):
        actions = rng.uniform(-1, 1, (num_games, p, 2))
        batch, out = step(batch, actions, params, inplace=True)
        goals += int(out.goals.sum())
        for b in range(num_games):
            singles[b], single_out = step(singles[b], actions[b : b + 1], params, inplace=True)
            np.testing.assert_array_equal(single_out.rewards[0], out.rewards[b])
            np.testing.assert_array_equal(single_out.done[0], out.done[b])
    for b in range(num_games):
        assert_states_equal(singles[b], batch.take([b]))
    assert (batch.t == 20).all()
    assert goals >= 2


def test_reset_of_a_batch_equals_resets_of_its_games():
    params = EnvParams.for_team_size(5)
    batch = reset(params, 4, seed=11)
    for b in range(4):
        assert_states_equal(reset(params, 1, seed=11, first_game=b), batch.take([b]))


def test_seeds_reproduce_and_differ():
    params = EnvParams.for_team_size(11)
    a, b, c = reset(params, 8, seed=1), reset(params, 8, seed=1), reset(params, 8, seed=2)
    assert_states_equal(a, b)
    assert not np.array_equal(a.pos, c.pos)
    assert not np.array_equal(a.pos[0], a.pos[1])  # games of one batch differ too
    actions = np.random.default_rng(0).uniform(-1, 1, (8, 22, 2))
    assert_states_equal(step(a, actions, params)[0], step(b, actions, params)[0])


def test_eleven_a_side_formation_with_noise_in_the_own_half():
    params = EnvParams.for_team_size(11)
    state = reset(params, 500, seed=0)
    home, away = state.pos[:, :11], state.pos[:, 11:]
    offset = home - FORMATION_11
    assert np.abs(offset).max() <= 5.5 + 1e-12
    assert np.abs(offset).max() > 5.0  # the noise spans its range
    assert (home[..., 0] <= 0).all()
    assert (home[:, 0, 0] >= -50).all()  # the keeper clipped to the pitch
    # The away team is mirrored through the centre spot, with its own noise.
    assert np.abs(-away - FORMATION_11).max() <= 5.5 + 1e-12
    assert (away[..., 0] >= 0).all()
    assert not np.allclose(-away, home)
    np.testing.assert_array_equal(state.start_pos, state.pos)
    assert np.ptp(state.heading) > 6.0  # headings uniform on the circle


@pytest.mark.parametrize(("sizes", "spawn"), [((3, 3), "formation"), ((11, 11), "random")])
def test_other_spawns_are_uniform_in_the_own_half(sizes, spawn):
    params = EnvParams(team_sizes=sizes, spawn=spawn)
    state = reset(params, 400, seed=0)
    home, away = state.pos[:, : sizes[0]], state.pos[:, sizes[0] :]
    assert (home[..., 0] <= 0).all()
    assert (away[..., 0] >= 0).all()
    # Uniform over the half: mean x near -25, spread of y near the pitch width.
    assert home[..., 0].mean() == pytest.approx(-25, abs=2)
    assert np.ptp(home[..., 1]) > 65


def test_ball_spawn_modes():
    centre = reset(EnvParams.for_team_size(1, ball_spawn="centre"), 50, seed=0)
    np.testing.assert_array_equal(centre.ball_pos, 0.0)
    spots = reset(EnvParams.for_team_size(1, ball_spawn="random"), 500, seed=0).ball_pos
    assert np.abs(spots[:, 0]).max() <= 45
    assert np.abs(spots[:, 1]).max() <= 30
    assert np.abs(spots[:, 0]).max() > 40


@pytest.mark.parametrize("bad", [0, 12, -1])
def test_team_size_outside_1_to_11_is_rejected(bad):
    with pytest.raises(ValueError, match=r"outside 1\.\.11"):
        EnvParams.for_team_size(bad)
    with pytest.raises(ValueError, match="away"):
        EnvParams(team_sizes=(3, bad))


def test_bad_params_are_rejected_with_the_allowed_values():
    with pytest.raises(ValueError, match="'formation' or 'random'"):
        EnvParams(spawn="grid")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="'random' or 'centre'"):
        EnvParams(ball_spawn="corner")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="int"):
        EnvParams(team_sizes=(2.5, 2))  # type: ignore[arg-type]


def test_bad_actions_are_rejected():
    params = EnvParams.for_team_size(2)
    state = reset(params, 3, seed=0)
    with pytest.raises(ValueError, match=r"shape \(3, 4, 2\)"):
        step(state, np.zeros((3, 4)), params)
    with pytest.raises(ValueError, match=r"shape \(3, 4, 2\)"):
        step(state, np.zeros((3, 2, 2)), params)
    bad = np.zeros((3, 4, 2))
    bad[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match=r"NaN.*\[1, 2, 0\]"):
        step(state, bad, params)
    with pytest.raises(ValueError, match="num_games"):
        reset(params, 0)


def test_the_kernels_take_the_state_arrays_in_field_order() -> None:
    state = core.reset(EnvParams.for_team_size(2), 3, seed=0)
    names = tuple(f.name for f in dataclasses.fields(state))
    assert names == kernels.STATE_FIELDS
    assert all(a is getattr(state, n) for a, n in zip(state.arrays(), names, strict=True))
