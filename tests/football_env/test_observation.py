"""The observation contract: egocentric features, the 180° cone, canonical frames, mirroring."""

from __future__ import annotations

import math

import numpy as np
import pytest

from football_env import AWAY, HOME, EnvParams, core, make_state, mirror, observe, reset, step
from football_env.observation import (
    BALL,
    G_BALL,
    G_OPPONENTS,
    G_TEAM,
    OPPONENTS,
    OPPONENTS_MASK,
    SELF,
    TEAMMATES,
    TEAMMATES_MASK,
    block_layout,
    block_views,
    empty_global_state,
    empty_observation,
    observation_space,
)


def played(params: EnvParams, num_games: int = 16, steps: int = 30, seed: int = 0):
    """A batch of games after some random steps, so velocities and actions are non-zero."""
    rng = np.random.default_rng(seed)
    state = reset(params, num_games, seed)
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (num_games, params.num_players, 2))
        state, _ = step(state, actions, params, inplace=True)
    return state


def ego_x(state, viewer: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Ego x of target players [K] seen by viewer players [N]: [B, N, K], computed by hand."""
    d = state.pos[:, None, target] - state.pos[:, viewer, None]  # [B, N, K, 2]
    h = state.heading[:, viewer, None]
    return d[..., 0] * np.cos(h) + d[..., 1] * np.sin(h)


@pytest.mark.parametrize("sizes", [(11, 11), (2, 2), (1, 1), (3, 5)])
def test_vision_mask_is_exactly_ego_x_positive(sizes):
    params = EnvParams(team_sizes=sizes)
    state = played(params)
    n_home, n_away = sizes
    home, away = np.arange(n_home), np.arange(n_home, n_home + n_away)
    for team, own, opp in ((HOME, home, away), (AWAY, away, home)):
        obs, _ = observe(state, params, team)
        ex_opp = ego_x(state, own, opp)
        np.testing.assert_array_equal(obs[OPPONENTS_MASK], (ex_opp > 0).astype(np.float32))
        ex_own = ego_x(state, own, own)
        for i in range(len(own)):
            others = np.delete(np.arange(len(own)), i)
            expected = (ex_own[:, i, others] > 0).astype(np.float32)
            np.testing.assert_array_equal(obs[TEAMMATES_MASK][:, i], expected)
        # The ball's visible flag follows the same rule.
        d = state.ball_pos[:, None] - state.pos[:, own]
        h = state.heading[:, own]
        ball_ex = d[..., 0] * np.cos(h) + d[..., 1] * np.sin(h)
        np.testing.assert_array_equal(obs[BALL][..., 0], (ball_ex > 0).astype(np.float32))
        # Invisible entities carry no information.
        assert not obs[OPPONENTS][obs[OPPONENTS_MASK] == 0].any()
        assert not obs[TEAMMATES][obs[TEAMMATES_MASK] == 0].any()
        assert not obs[BALL][obs[BALL][..., 0] == 0].any()


def test_egocentric_features_of_a_hand_built_scene():
    params = EnvParams.for_team_size(2)
    # Home 0 at (10, 5) facing +y (heading pi/2): its frame has x = world +y, y = world -x.
    pos = np.array([(10.0, 5.0), (10.0, 15.0), (0.0, 0.0), (20.0, -5.0)])
    heading = np.array([math.pi / 2, 0.0, math.pi, 0.0])
    vel = np.array([(0, 0), (1.0, 0.0), (0, 0), (0, 0)])
    state = make_state(
        params,
        pos=pos,
        heading=heading,
        vel=vel,
        ball_pos=(10.0, 25.0),
        ball_vel=(0.0, 2.5),
        last_action=np.array([(0.5, -0.5), (1.0, 0.25), (0, 0), (0, 0)]),
        t=100,
    )
    obs, glob = observe(state, params, HOME)
    me = obs[SELF][0, 0]
    np.testing.assert_allclose(
        me, [10 / 50, 5 / 35, 0.0, 1.0, 0.5, -0.5, 10 / 50, 5 / 35, 0.75], atol=1e-6
    )
    # Ball 20 straight ahead, moving 2.5 straight ahead.
    np.testing.assert_allclose(obs[BALL][0, 0], [1.0, 20 / 50, 0.0, 2.5 / 5, 0.0], atol=1e-6)
    # Teammate 10 ahead, facing world +x = 90° to my right: relative heading -pi/2.
    # Its velocity (1, 0) is to my right: ego (0, -1) / 2.
    np.testing.assert_allclose(
        obs[TEAMMATES][0, 0, 0], [10 / 50, 0.0, 0.0, -1.0, 0.0, -0.5, 1.0, 0.25], atol=1e-6
    )
    # Opponents at world (0, 0) and (20, -5) are behind me (ego x = -5, -10): not visible.
    np.testing.assert_array_equal(obs[OPPONENTS_MASK][0, 0], [0.0, 0.0])
    # Global state of home: untransformed world values.
    np.testing.assert_allclose(glob[G_BALL][0], [10 / 50, 25 / 35, 0.0, 0.5, 0.75], atol=1e-6)
    np.testing.assert_allclose(glob[G_TEAM][0, 1, :6], [0.2, 15 / 35, 1, 0, 0.5, 0], atol=1e-6)
    # The away team sees the world rotated by pi: its player 1 at (20, -5) facing 0 is at
    # canonical (-20, 5) facing pi.
    obs_away, glob_away = observe(state, params, AWAY)
    np.testing.assert_allclose(obs_away[SELF][0, 1, :4], [-0.4, 5 / 35, -1.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(glob_away[G_OPPONENTS][0, 0, :2], [-0.2, -5 / 35], atol=1e-6)


@pytest.mark.parametrize("sizes", [(11, 11), (2, 3)])
def test_mirroring_a_game_swaps_the_teams_observations(sizes):
    params = EnvParams(team_sizes=sizes)
    state = played(params)
    mirrored, mparams = mirror(state, params)
    for team in (HOME, AWAY):
        obs, glob = observe(state, params, team)
        mobs, mglob = observe(mirrored, mparams, 1 - team)
        for key in obs:
            np.testing.assert_allclose(obs[key], mobs[key], atol=1e-6, err_msg=key)
        for key in glob:
            np.testing.assert_allclose(glob[key], mglob[key], atol=1e-6, err_msg=key)


def test_mirrored_games_evolve_as_mirrors():
    params = EnvParams.for_team_size(3, shaping=True)
    state = played(params, steps=5)
    mirrored, mparams = mirror(state, params)
    rng = np.random.default_rng(1)
    for _ in range(20):
        actions = rng.uniform(-1, 1, (state.num_games, 6, 2))
        state, out = step(state, actions, params, auto_reset=False)
        mirrored, mout = step(mirrored, actions[:, np.r_[3:6, 0:3]], mparams, auto_reset=False)
        np.testing.assert_allclose(mirrored.pos, -state.pos[:, np.r_[3:6, 0:3]], atol=1e-9)
        np.testing.assert_allclose(mout.rewards, out.rewards[:, np.r_[3:6, 0:3]], atol=1e-5)


def test_observations_lie_in_the_gymnasium_space():
    params = EnvParams(team_sizes=(1, 4))
    state = played(params, num_games=4)
    for team in (HOME, AWAY):
        space = observation_space(params, team)
        obs, _ = observe(state, params, team)
        for b in range(4):
            for i in range(params.team_sizes[team]):
                assert space.contains({k: v[b, i] for k, v in obs.items()})


def test_observe_writes_into_given_buffers():
    params = EnvParams.for_team_size(2)
    state = played(params, num_games=3)
    fresh = observe(state, params, HOME)
    buffers = observe(reset(params, 3, seed=9), params, HOME)
    written = observe(state, params, HOME, out=buffers)
    assert written[0] is buffers[0]
    for key in fresh[0]:
        np.testing.assert_array_equal(written[0][key], fresh[0][key])
    assert written[1][G_TEAM].shape == (3, 2, 10)


@pytest.mark.parametrize("params", [EnvParams(team_sizes=(3, 2)), EnvParams.rcss(2)])
def test_one_block_holds_what_separate_views_hold(params):
    # advance_and_observe_block writes every entry of the block, each where block_views
    # finds it, with what advance_and_observe writes into arrays of their own.
    state = played(params, num_games=3)
    twin = state.copy()
    actions = np.random.default_rng(1).uniform(-1, 1, (3, params.num_players, 2))
    views = tuple(
        (empty_observation(params, team, 3), empty_global_state(params, team, 3))
        for team in (HOME, AWAY)
    )
    size, _ = block_layout(params, 3)
    block = np.full(size, np.nan, np.float32)
    code, out = core.advance_and_observe(state, actions, params, views=views)
    block_code, block_out = core.advance_and_observe_block(twin, actions, params, block)
    assert code == block_code == -1
    assert not np.isnan(block).any()
    for separate, in_block in zip(views, block_views(block, params, 3), strict=True):
        for arrays, block_arrays in zip(separate, in_block, strict=True):
            assert list(block_arrays) == list(arrays)
            for key, value in arrays.items():
                np.testing.assert_array_equal(block_arrays[key], value)
    np.testing.assert_array_equal(block_out.rewards, out.rewards)
    np.testing.assert_array_equal(twin.pos, state.pos)
