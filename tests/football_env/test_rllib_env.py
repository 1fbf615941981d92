"""`FootballRLlibEnv`: football_env as an RLlib multi-agent env (the `rllib` extra)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip(
    "ray.rllib", reason='ray.rllib needs the rllib extra: pip install -e ".[rllib]"'
)

from gymnasium import spaces
from ray.rllib.utils.pre_checks.env import check_multiagent_environments

from football_env.integrations.rllib_env import (
    ENV_NAME,
    FootballRLlibEnv,
    register,
    team_policies,
    team_policy,
)
from football_env.observation import OBS_KEYS
from football_env.parallel_env import FootballParallelEnv
from football_env.params import AWAY
from football_env.teams import make_team

EPISODE = 12


@pytest.mark.parametrize(
    ("team_size", "sides"), [(1, "home"), (2, "away"), (3, "both"), (11, "home")]
)
def test_rllibs_env_checker_passes(team_size, sides):
    env = FootballRLlibEnv({"team_size": team_size, "sides": sides, "episode_length": EPISODE})
    check_multiagent_environments(env)
    players = team_size * (2 if sides == "both" else 1)
    assert len(env.possible_agents) == players
    assert all(agent.startswith(sides) or sides == "both" for agent in env.possible_agents)
    assert all(isinstance(space, spaces.Box) for space in env.observation_spaces.values())


def test_an_episode_is_football_env_against_the_named_bot():
    """Home plays fixed actions in both, away the naive team: the same rewards and (flattened)
    observations step by step; the episode ends truncated for every agent, with an outcome."""
    env = FootballRLlibEnv({"team_size": 2, "opponent": "naive", "episode_length": EPISODE})
    game = FootballParallelEnv(team_size=2, episode_length=EPISODE)
    naive = make_team("naive", game.params, AWAY)
    obs, _ = env.reset(seed=3)
    real, _ = game.reset(seed=3)
    home = {agent: np.array([0.8, -0.3], dtype=np.float32) for agent in env.possible_agents}
    for t in range(EPISODE):
        for agent in env.possible_agents:
            np.testing.assert_array_equal(
                obs[agent], spaces.flatten(game.observation_space(agent), real[agent])
            )
        away_obs = {
            key: np.stack([real["away_0"][key], real["away_1"][key]])[None] for key in OBS_KEYS
        }
        away = naive.act(away_obs)[0]  # [2, 2]: the bot's batch of one game
        real, real_rewards, *_ = game.step({**home, "away_0": away[0], "away_1": away[1]})
        obs, rewards, terminated, truncated, infos = env.step(home)
        assert rewards == {agent: real_rewards[agent] for agent in env.possible_agents}
        assert terminated == {"home_0": False, "home_1": False, "__all__": False}
        last = t == EPISODE - 1
        assert truncated == {"home_0": last, "home_1": last, "__all__": last}
    assert set(infos) == {"home_0", "home_1"}
    assert infos["home_0"]["outcome"] in (0.0, 0.5, 1.0)


def test_one_shared_policy_per_learning_side():
    assert team_policy("home_10") == "home"
    assert team_policies({"sides": "away"})["policies"] == {"away"}
    assert team_policies({"sides": "both"})["policies"] == {"home", "away"}
    with pytest.raises(ValueError, match="sides must be one of"):
        FootballRLlibEnv({"sides": "left"})


def test_registered_by_name():
    from ray.tune.registry import ENV_CREATOR, _global_registry

    register()
    env = _global_registry.get(ENV_CREATOR, ENV_NAME)({"team_size": 1, "opponent": "random"})
    assert isinstance(env, FootballRLlibEnv)
    assert env.possible_agents == ["home_0"]


def test_two_iterations_of_rllibs_ppo(ray_cluster, one_thread):
    """RLlib's PPO on the new API stack, 2v2 against the naive team: each iteration samples
    its batch of env steps and trains the shared `home` policy on it, with finite losses."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    env_config = {"team_size": 2, "opponent": "naive", "episode_length": 50}
    config = (
        PPOConfig()
        .environment(FootballRLlibEnv, env_config=env_config)
        .multi_agent(**team_policies(env_config))
        .env_runners(num_env_runners=0, rollout_fragment_length=100)
        .learners(num_learners=0)
        .training(train_batch_size_per_learner=200, minibatch_size=100, num_epochs=1)
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=[32]))
        .debugging(seed=0)
    )
    algo = config.build_algo()
    try:
        sampled = []
        for _ in range(2):
            result = algo.train()
            sampled.append(result["env_runners"]["num_env_steps_sampled_lifetime"])
            losses = result["learners"]["home"]
            assert losses["num_module_steps_trained"] >= 200  # 2 players x 200 env steps, and more
            for key in ("policy_loss", "vf_loss", "entropy"):
                assert np.isfinite(losses[key]), (key, losses[key])
    finally:
        algo.stop()
    assert sampled[0] >= 200
    assert sampled[1] >= sampled[0] + 200
