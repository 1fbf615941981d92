"""RCSSParallelEnv and RCSSVectorEnv without a server: configuration, spaces, clear errors."""

from __future__ import annotations

import shutil

import pytest

from football_env.observation import OBS_KEYS, observation_space
from football_env.params import AWAY, HOME, EnvParams
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.parallel import RCSSParallelEnv
from rcss_bridge.env.vector import RCSSVectorEnv
from rcss_bridge.server.process import RcssBinaryNotFound

needs_server = pytest.mark.skipif(
    shutil.which("rcssserver") is None, reason="rcssserver 19 is not on PATH"
)


def test_missing_binary_is_the_server_layers_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(RcssBinaryNotFound, match="rcssserver not found on PATH"):
        RCSSParallelEnv(team_size=2)
    with pytest.raises(RcssBinaryNotFound):
        RCSSVectorEnv(2, EnvParams.for_team_size(1))


@pytest.mark.parametrize(
    ("field", "value"),
    [("action_mode", "discrete"), ("vision", "xray"), ("view_width", "huge"),
     ("set_pieces", "never")],
)  # fmt: skip
def test_config_rejects_unknown_choices(field, value):
    with pytest.raises(ValueError, match=field):
        RcssEnvConfig(**{field: value})


def test_config_view_period():
    assert RcssEnvConfig().view_period == 3  # wide: a see every third cycle
    assert RcssEnvConfig(view_width="normal").view_period == 2


@needs_server
def test_agents_and_spaces_match_football_env():
    # building the env starts no server: that is reset's job
    params = EnvParams(team_sizes=(3, 2))
    env = RCSSParallelEnv(RcssEnvConfig(params=params, action_mode="simple"))
    assert env.game.server.pid is None
    assert env.possible_agents == ["home_0", "home_1", "home_2", "away_0", "away_1"]
    assert env.observation_space("away_1") == observation_space(params, AWAY)
    assert list(env.observation_space("home_0")) == sorted(OBS_KEYS)
    assert env.observation_space("home_0") is env.observation_space("home_0")
    assert env.action_space("home_0").shape == (2,)
    assert RCSSParallelEnv(team_size=1).action_space("away_0").shape == (11,)  # hybrid


@needs_server
def test_vector_env_spaces_and_shaping():
    hybrid = RCSSVectorEnv(1, config=RcssEnvConfig(action_mode="hybrid"))
    assert hybrid.action_space.shape == (11,)
    env = RCSSVectorEnv(3, EnvParams.for_team_size(2, episode_length=50))
    assert env.team_sizes == (2, 2)
    assert env.params.episode_length == 50
    assert env.action_space.shape == (2,)
    assert env.observation_space(HOME) == observation_space(env.params, HOME)
    assert all(game.server.pid is None for game in env.games)
    env.set_shaping(False)
    assert not env.params.shaping
    assert not any(game.params.shaping for game in env.games)
    assert env.state_dict() == {"seed": 0, "shaping": False}
