"""`RCSSParallelEnv` as a PettingZoo env without a server: its game (`RcssGame`) is stood in
for by one football_env game with `RcssGame`'s surface, so the adapter's own work (agents,
spaces, action checks, per-agent observations and infos, a broken-off episode) is tested
everywhere; `test_env_live` runs it on a real rcssserver."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test
from rcss_stand_in import StandInGame

from football_env.parallel_env import OUTCOME, SCORE
from football_env.params import HOME, EnvParams
from rcss_bridge.env import parallel as rcss_env
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.parallel import MISSED_CYCLES, SERVER_ERROR, RCSSParallelEnv


@pytest.fixture
def stand_in(monkeypatch: pytest.MonkeyPatch) -> type[StandInGame]:
    monkeypatch.setattr(rcss_env, "RcssGame", StandInGame)
    monkeypatch.setattr(StandInGame, "fail_at", None)  # a test's setting ends with it
    return StandInGame


def make_env(team_size: int = 2, episode: int = 30) -> RCSSParallelEnv:
    params = EnvParams.for_team_size(team_size).replace(episode_length=episode)
    return RCSSParallelEnv(RcssEnvConfig(params=params, action_mode="simple"))


@pytest.mark.parametrize("team_size", [1, 3])
def test_the_adapter_passes_pettingzoos_parallel_api_test(stand_in, team_size) -> None:
    parallel_api_test(make_env(team_size), num_cycles=70)


def test_an_episode_ends_truncated_with_outcomes_and_missed_cycles(stand_in) -> None:
    env = make_env(team_size=2, episode=30)
    _, infos = env.reset(seed=0)
    assert env.agents == ["home_0", "home_1", "away_0", "away_1"]
    assert infos["away_1"][SCORE] == (0, 0)
    assert infos["home_0"][MISSED_CYCLES] == 0
    steps = 0
    while env.agents:
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        _, _, terminations, truncations, infos = env.step(actions)
        steps += 1
        if steps == 3:
            assert all(info[MISSED_CYCLES] == 1 for info in infos.values())
    assert steps == 30
    assert all(truncations.values())
    assert not any(terminations.values())
    assert infos["home_0"][OUTCOME] + infos["away_0"][OUTCOME] == 1.0
    assert SERVER_ERROR not in infos["home_0"]
    assert env.state().shape == (sum(v.size for v in env.global_state(HOME).values()),)


def test_a_broken_off_episode_truncates_every_agent_with_the_error(stand_in) -> None:
    stand_in.fail_at = 5
    env = make_env(team_size=1, episode=30)
    env.reset(seed=1)
    for _ in range(5):
        actions = {agent: np.zeros(2, np.float32) for agent in env.agents}
        _, _, _, truncations, infos = env.step(actions)
    assert env.agents == []
    assert all(truncations.values())
    assert infos["home_0"][SERVER_ERROR].startswith("RcssServerDied")
    env.close()
    assert env.game.closed  # type: ignore[attr-defined]


def test_bad_actions_are_named(stand_in) -> None:
    env = make_env(team_size=1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"missing \['away_0'\]"):
        env.step({"home_0": np.zeros(2)})
    with pytest.raises(ValueError, match=r"action of away_0 must have shape \(2,\)"):
        env.step({"home_0": np.zeros(2), "away_0": np.zeros(3)})


def test_the_vector_env_checks_the_whole_batch_before_stepping_any_game(monkeypatch) -> None:
    """A NaN in game 1's actions: no game is stepped, game 0 included (issue 11, item 3)."""
    from rcss_bridge.env import vector

    stepped: list[int] = []

    class Counting(StandInGame):
        def send(self, actions: np.ndarray) -> None:
            stepped.append(id(self))
            super().send(actions)

    monkeypatch.setattr(vector, "RcssGame", Counting)
    params = EnvParams.for_team_size(1).replace(episode_length=10)
    env = vector.RCSSVectorEnv(2, params, config=RcssEnvConfig(action_mode="simple"))
    env.reset(seed=0)
    home = np.zeros((2, 1, 2))
    away = np.zeros((2, 1, 2))
    away[1, 0, 1] = np.nan
    with pytest.raises(
        ValueError, match=r"away actions contain NaN or inf \(first at index \[1, 0, 1\]\)"
    ):
        env.step(home, away)
    assert stepped == []
    env.step(home, np.zeros((2, 1, 2)))
    assert len(stepped) == 2


def test_the_vector_env_sends_to_every_game_before_it_waits_for_any(monkeypatch) -> None:
    """The servers run their cycles at the same time: a step is every game's `send`, then
    every game's `receive`, in game order."""
    from rcss_bridge.env import vector

    monkeypatch.setattr(vector, "RcssGame", StandInGame)
    monkeypatch.setattr(StandInGame, "events", [])
    params = EnvParams.for_team_size(1).replace(episode_length=10)
    env = vector.RCSSVectorEnv(3, params, config=RcssEnvConfig(action_mode="simple"))
    env.reset(seed=0)
    games = [id(game) for game in env.games]
    for _ in range(2):
        env.step(np.zeros((3, 1, 2)), np.zeros((3, 1, 2)))
    step = [("send", g) for g in games] + [("receive", g) for g in games]
    assert StandInGame.events == step + step


@pytest.mark.parametrize("failing", [1, 3])  # 3: RESET_ATTEMPTS, every reset fails
def test_a_server_that_fails_while_its_game_resets_is_replaced(monkeypatch, caplog, failing):
    """A server that dies in the kick-off cycle of the next episode: the finished episode
    stands, that game's server is replaced (counted in `failures`, one warning each) and
    the step returns; a server that fails every reset ends with one `RcssError`."""
    from rcss_bridge.env import vector
    from rcss_bridge.server.process import RcssError, RcssServerDied

    resets: list[int] = []

    class DiesAtKickOff(StandInGame):
        def reset(self, rng: np.random.Generator):
            resets.append(id(self))
            if len(resets) > 2 and len(resets) <= 2 + failing:  # the resets after an episode
                raise RcssServerDied(-9, "line 1 of its output\nline 2")
            return super().reset(rng)

    monkeypatch.setattr(vector, "RcssGame", DiesAtKickOff)
    params = EnvParams.for_team_size(1).replace(episode_length=4)
    env = vector.RCSSVectorEnv(2, params, config=RcssEnvConfig(action_mode="simple"))
    env.reset(seed=0)
    zeros = np.zeros((2, 1, 2))
    for _ in range(3):
        env.step(zeros, zeros)
    assert vector.RESET_ATTEMPTS == 3
    if failing == vector.RESET_ATTEMPTS:
        with pytest.raises(RcssError, match=r"^game 0: its server failed 3 resets in a row"):
            env.step(zeros, zeros)
        assert env.failures == 3
        return
    with caplog.at_level("WARNING", logger=vector.__name__):
        out = env.step(zeros, zeros)  # the last step of both episodes
    assert out.done.all()  # the episodes ended as they should
    assert not out.truncated.any()
    assert env.failures == failing
    warnings = [r.getMessage() for r in caplog.records]
    assert warnings == [  # one line, without the server's output
        "game 0: RcssServerDied: rcssserver exited with code -9 while it reset; its server restarts"
    ]
    assert env.step(zeros, zeros).done.sum() == 0  # both games play on, fresh episodes
