"""`FootballTorchRLEnv`: football_env as a batched TorchRL environment (the `torchrl` extra)."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from torchrl.envs.utils import check_env_specs  # noqa: E402

from football_env.integrations.torchrl_env import FootballTorchRLEnv  # noqa: E402
from football_env.params import AWAY, HOME, EnvParams  # noqa: E402
from football_env.teams import make_team  # noqa: E402
from football_env.vector_env import VectorFootballEnv  # noqa: E402

EPISODE = 12


def params(team_size: int) -> EnvParams:
    return EnvParams.for_team_size(team_size).replace(episode_length=EPISODE)


@pytest.mark.parametrize(("team_size", "opponent"), [(2, "naive"), (1, None), (3, "teamwork")])
def test_torchrls_spec_check_passes(team_size, opponent):
    check_env_specs(FootballTorchRLEnv(3, params(team_size), opponent=opponent, seed=1))


def test_a_rollout_is_football_env_played_by_the_same_teams():
    """Home plays the same fixed actions in both, away the naive team: the same rewards,
    done flags and observations, step by step (after `self` -> `own`)."""
    env = FootballTorchRLEnv(4, params(2), opponent="naive", seed=5)
    env.set_seed(7)
    home = torch.tensor([0.8, -0.3]).expand(4, 2, 2)
    td = env.rollout(2 * EPISODE + 3, policy=lambda td: td.set(("home", "action"), home),
                     break_when_any_done=False)  # fmt: skip
    games = VectorFootballEnv(4, params(2), seed=5)
    naive = make_team("naive", params(2), AWAY, seed=5)
    out = games.reset(seed=7)
    for t in range(2 * EPISODE + 3):
        np.testing.assert_array_equal(td["home", "observation", "own"][:, t], out.obs[HOME]["self"])
        out = games.step(home.numpy(), naive.act(out.obs[AWAY]))
        step = td["next"][:, t]
        np.testing.assert_array_equal(step["home", "reward"][..., 0], out.reward[HOME])
        np.testing.assert_array_equal(step["done"][:, 0], out.done)
        np.testing.assert_array_equal(step["truncated"][:, 0], out.done)
        assert not step["terminated"].any()
    assert td["next", "done"].sum() == 2 * 4  # every game ended twice, all at once


def test_after_done_the_reset_hands_out_the_next_episodes_first_observation():
    env = FootballTorchRLEnv(2, params(1), opponent="random")
    td = env.reset()
    for _ in range(EPISODE):
        td = env.step(td.set(("home", "action"), torch.zeros(2, 1, 2)))["next"]
    assert td["done"].all()
    again = env.reset(td.select().set("_reset", td["done"].clone()))
    torch.testing.assert_close(again["home", "observation"], td["home", "observation"])
    assert not again["done"].any()
    fresh = env.reset()  # without `_reset`: new episodes from the next seed
    assert not torch.equal(fresh["home", "observation", "own"], td["home", "observation", "own"])


def test_with_no_opponent_the_caller_plays_both_groups():
    env = FootballTorchRLEnv(2, params(2), opponent=None)
    assert env.groups == ("home", "away")
    td = env.rollout(3)
    assert td["away", "action"].shape == (2, 3, 2, 2)
    assert td["next", "away", "reward"].shape == (2, 3, 2, 1)


def test_a_trained_team_from_the_zoo_is_an_opponent():
    """mappo's players are `Opponent`s: the 2v2 zoo team plays away, told of each episode's
    start (its LSTM state restarts), and the specs hold."""
    from mappo.algorithm.players import make_player
    from mappo.evaluation.contestants import load_contestant, parse_team

    zoo = load_contestant(parse_team("zoo:2v2")).who
    starts = []

    class Watched:
        def __init__(self):
            self.player = make_player(zoo, params=params(2), team=AWAY, num_games=3)

        def act(self, obs, begins):
            starts.append(begins.copy())
            return self.player.act(obs, begins)

    env = FootballTorchRLEnv(3, params(2), opponent=Watched())
    check_env_specs(env)
    starts.clear()
    env.rollout(EPISODE + 2, break_when_any_done=False)
    assert [bool(s.all()) for s in starts] == [True] + [False] * (EPISODE - 1) + [True, False]
