"""A scripted side (`RcssEnvConfig.scripted`: the rcss naive team) and the true state on
football_env's pitch (`RCSSVectorEnv.state`, `played`, `football_frame`).

The live tests (skipped without rcssserver on PATH) play short 1v1 episodes; nothing is timed.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from football_env.observation import G_BALL, G_OPPONENTS, G_TEAM
from football_env.params import AWAY, HOME, EnvParams
from rcss_bridge.contract.frames import Scales
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.vector import RCSSVectorEnv, football_frame

SCALE = np.array([50.0, 35.0])  # football_env's half pitch: normalised -> pitch units
live = pytest.mark.skipif(shutil.which("rcssserver") is None, reason="rcssserver is not on PATH")


def test_scripted_names_a_script_per_team():
    assert RcssEnvConfig(scripted=(None, "naive")).scripted == (None, "naive")
    with pytest.raises(ValueError, match=r"scripted away team must be one of \('naive',\)"):
        RcssEnvConfig(scripted=(None, "teamwork"))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"scripted must be \(home, away\)"):
        RcssEnvConfig(scripted=("naive",))  # type: ignore[arg-type]


def test_football_frame_scales_the_server_pitch_onto_football_envs():
    # the server's y points down: (10.5, 6.8) is below the centre line, y < 0 here;
    # x: 10.5 * 50 / 52.5 = 10, y: -6.8 * 35 / 34 = -7
    points = np.array([[10.5, 6.8], [-52.5, -34.0]])  # [2, 2]
    np.testing.assert_allclose(
        football_frame(xy=points, scales=Scales(), params=EnvParams()),
        [[10.0, -7.0], [-50.0, 35.0]],
    )


@live
def test_a_scripted_naive_side_ignores_its_actions_and_scores():
    # away is the rcss naive team, given backward dashes (-1, 0) that it must ignore; home
    # stands still; the ball starts at the centre spot
    length = 400
    params = EnvParams.for_team_size(1, episode_length=length).replace(ball_spawn="centre")
    config = RcssEnvConfig(params=params, action_mode="simple", scripted=(None, "naive"))
    home = np.zeros((1, 1, 2))
    away = np.tile([-1.0, 0.0], (1, 1, 1))
    goals = np.zeros(2, dtype=np.int64)
    away_moves = []
    with RCSSVectorEnv(1, config=config, seed=0) as env:
        out = env.reset(seed=0)
        for t in range(length):
            state = env.state
            assert state.t.tolist() == [t]
            # the true state is the critic's global state, un-normalised (x * 50, y * 35)
            glob = out.global_state[HOME]
            seen = np.concatenate([glob[G_TEAM][0, :, :2], glob[G_OPPONENTS][0, :, :2]])
            np.testing.assert_allclose(state.pos[0], seen * SCALE, atol=1e-4)
            np.testing.assert_allclose(state.ball_pos[0], glob[G_BALL][0, :2] * SCALE, atol=1e-4)
            out = env.step(home, away)
            goals += out.goals[0]
            played_home, played_away = env.played  # [1, 1, 2] each
            assert played_home.tolist() == [[[0.0, 0.0]]]
            away_moves.append(float(played_away[0, 0, 0]))
        assert out.done.tolist() == [True]
    assert goals[AWAY] >= 1, f"the naive side scored no goal in {length} cycles"
    assert goals[HOME] == 0
    assert min(away_moves) >= 0.0  # never the backward dash it was given
    assert max(away_moves) == 1.0  # its own full-power dashes
