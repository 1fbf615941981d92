"""The PettingZoo adapter and the batched vector API."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from football_env import AWAY, HOME, OBS_KEYS, EnvParams
from football_env.observation import G_TEAM, OPPONENTS, SELF, TEAMMATES
from football_env.parallel_env import FootballParallelEnv
from football_env.vector_env import VectorFootballEnv


@pytest.mark.parametrize("team_size", [1, 2, 5, 11])
def test_parallel_api(team_size):
    parallel_api_test(FootballParallelEnv(team_size=team_size), num_cycles=450)


def test_parallel_api_asymmetric_teams():
    parallel_api_test(FootballParallelEnv(EnvParams(team_sizes=(1, 3))), num_cycles=100)


@pytest.mark.parametrize("team_size", [1, 11])
def test_parallel_seed(team_size):
    parallel_seed_test(lambda: FootballParallelEnv(team_size=team_size))


def test_episode_truncates_after_400_steps_with_outcomes():
    env = FootballParallelEnv(team_size=2)
    obs, infos = env.reset(seed=5)
    assert env.agents == ["home_0", "home_1", "away_0", "away_1"]
    assert obs["home_0"][TEAMMATES].shape == (1, 8)
    assert infos["away_1"]["score"] == (0, 0)
    steps = 0
    while env.agents:
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        _, _, terminations, truncations, infos = env.step(actions)
        steps += 1
    assert steps == 400
    assert all(truncations.values())
    assert not any(terminations.values())
    home, away = infos["home_0"], infos["away_0"]
    assert home["score"] == away["score"][::-1]
    assert home["outcome"] + away["outcome"] == 1.0
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step(actions)


def test_reset_with_a_seed_reproduces_and_without_continues():
    env = FootballParallelEnv(team_size=3)
    first, _ = env.reset(seed=1)
    again, _ = env.reset(seed=1)
    np.testing.assert_array_equal(first["away_2"][SELF], again["away_2"][SELF])
    other, _ = env.reset()
    assert not np.array_equal(first["away_2"][SELF], other["away_2"][SELF])


def test_parallel_env_rejects_bad_actions():
    env = FootballParallelEnv(team_size=1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"missing \['away_0'\]"):
        env.step({"home_0": np.zeros(2)})
    with pytest.raises(ValueError, match=r"unknown \['away_9'\]"):
        env.step({"home_0": np.zeros(2), "away_0": np.zeros(2), "away_9": np.zeros(2)})
    with pytest.raises(ValueError, match=r"action of away_0 must have shape \(2,\)"):
        env.step({"home_0": np.zeros(2), "away_0": np.zeros(3)})
    with pytest.raises(ValueError, match="NaN"):
        env.step({"home_0": np.zeros(2), "away_0": np.array([np.nan, 0.0])})
    with pytest.raises(ValueError, match="render_mode"):
        FootballParallelEnv(team_size=1, render_mode="human")
    with pytest.raises(ValueError, match=r"outside 1\.\.11"):
        FootballParallelEnv(team_size=12)


@pytest.mark.parametrize("sizes", [(1, 1), (2, 2), (3, 1), (1, 4)])
def test_parallel_env_is_a_batch_of_one(sizes):
    # The adapter's observations are the batched core's for the same game.
    n, m = sizes
    env = FootballParallelEnv(EnvParams(team_sizes=sizes))
    obs, _ = env.reset(seed=3)
    vec = VectorFootballEnv(1, env.params)
    vec.state = env.game_state.copy()
    actions = np.random.default_rng(0).uniform(-1, 1, (n + m, 2))
    obs, rewards, *_ = env.step(dict(zip(env.agents, actions, strict=True)))
    out = vec.step(actions[None, :n], actions[None, n:])
    for team, size in ((HOME, n), (AWAY, m)):
        for i in range(size):
            agent = f"{('home', 'away')[team]}_{i}"
            assert list(obs[agent]) == list(OBS_KEYS)
            for key in OBS_KEYS:
                np.testing.assert_array_equal(obs[agent][key], out.obs[team][key][0, i])
            assert rewards[agent] == pytest.approx(float(out.reward[team][0, i]))
    assert env.state().shape == (5 + (n + m) * 10,)


def test_parallel_env_observations_stay_as_handed_out():
    # Each step's observations are new arrays: what a caller keeps is not overwritten later.
    env = FootballParallelEnv(team_size=2)
    kept, _ = env.reset(seed=0)
    copies = {agent: {k: v.copy() for k, v in o.items()} for agent, o in kept.items()}
    for _ in range(3):
        env.step({agent: np.ones(2) for agent in env.agents})
    for agent, entries in copies.items():
        for key, value in entries.items():
            np.testing.assert_array_equal(kept[agent][key], value)


def test_vector_env_shapes_and_auto_reset():
    params = EnvParams(team_sizes=(3, 2), episode_length=10)
    env = VectorFootballEnv(num_games=4, params=params, seed=0)
    out = env.reset(seed=0)
    assert out.obs[HOME][TEAMMATES].shape == (4, 3, 2, 8)
    assert out.obs[AWAY][OPPONENTS].shape == (4, 2, 3, 8)
    assert out.global_state[AWAY][G_TEAM].shape == (4, 2, 10)
    assert out.reward[HOME].shape == (4, 3)
    rng = np.random.default_rng(0)
    for t in range(10):
        out = env.step(rng.uniform(-1, 1, (4, 3, 2)), rng.uniform(-1, 1, (4, 2, 2)))
        assert out.done.all() == (t == 9)
    # The finished episodes restarted: clock back at the start, outcomes for the ended games.
    np.testing.assert_array_equal(out.obs[HOME][SELF][..., 8], 1.0)
    assert (out.score == 0).all()
    np.testing.assert_array_equal(out.outcome.sum(axis=1), 1.0)
    assert env.observation_space(AWAY)[TEAMMATES].shape == (1, 8)
    assert env.action_space.shape == (2,)


def test_vector_env_copy_semantics():
    params = EnvParams.for_team_size(2)
    copying = VectorFootballEnv(2, params, seed=0)
    shared = VectorFootballEnv(2, params, seed=0, copy=False)
    a, b = copying.reset(seed=0), shared.reset(seed=0)
    kept_copy, kept_view = a.obs[HOME][SELF].copy(), b.obs[HOME][SELF]
    actions = np.ones((2, 2, 2))
    a2, b2 = copying.step(actions, actions), shared.step(actions, actions)
    np.testing.assert_array_equal(a.obs[HOME][SELF], kept_copy)  # untouched by the step
    assert b2.obs[HOME][SELF] is kept_view  # the buffer was reused...
    np.testing.assert_array_equal(b2.obs[HOME][SELF], a2.obs[HOME][SELF])  # ...with equal data


def test_vector_env_shaping_switch_and_errors():
    env = VectorFootballEnv(2, EnvParams.for_team_size(1), seed=0)
    env.reset()
    env.set_shaping(False)
    out = env.step(np.ones((2, 1, 2)), np.ones((2, 1, 2)))
    goal_free = out.goals.sum(axis=1) == 0
    assert (out.reward[HOME][goal_free] == 0).all()
    with pytest.raises(ValueError, match=r"home actions must have shape \(2, 1, 2\)"):
        env.step(np.ones((2, 2, 2)), np.ones((2, 1, 2)))
    with pytest.raises(ValueError, match="away actions contain NaN"):
        env.step(np.ones((2, 1, 2)), np.full((2, 1, 2), np.nan))
    with pytest.raises(ValueError, match="num_games"):
        VectorFootballEnv(0)


def test_vector_env_state_round_trip_continues_the_games_exactly() -> None:
    """Saved mid-episode (uint64 RNG keys stored as int64 bits, as checkpoints hold them),
    loaded into an env of other seed: both go on identically, through the episode end and
    the kick-offs drawn after it."""
    params = EnvParams.for_team_size(2).replace(episode_length=30)
    rng = np.random.default_rng(0)
    original = VectorFootballEnv(3, params, seed=1)
    original.reset()
    for _ in range(20):
        original.step(rng.uniform(-1, 1, (3, 2, 2)), rng.uniform(-1, 1, (3, 2, 2)))
    saved = original.state_dict()
    saved["state"]["rng_key"] = saved["state"]["rng_key"].view(np.int64)
    copy = VectorFootballEnv(3, params.replace(shaping=False), seed=7)
    copy.reset()
    now = copy.load_state_dict(saved)
    assert copy.params.shaping  # the switch travels with the state
    assert now.obs[HOME][SELF].shape == (3, 2, 9)
    for _ in range(15):  # past the end of the episode at step 30
        actions = rng.uniform(-1, 1, (3, 2, 2)), rng.uniform(-1, 1, (3, 2, 2))
        a, b = original.step(*actions), copy.step(*actions)
        for team in (HOME, AWAY):
            np.testing.assert_array_equal(a.reward[team], b.reward[team])
            for key in OBS_KEYS:
                np.testing.assert_array_equal(a.obs[team][key], b.obs[team][key])
    np.testing.assert_array_equal(original.state.pos, copy.state.pos)
    with pytest.raises(ValueError, match="saved state has 3 games, this env 2"):
        VectorFootballEnv(2, params).load_state_dict(saved)
