"""`keep_nearest_to_ball` on hand-worked positions, the positions it reads from a real global
state, and the filter in play: players see at most k others."""

from __future__ import annotations

import numpy as np
import pytest

from football_env.observation import (
    BALL,
    OPPONENTS,
    OPPONENTS_MASK,
    SELF,
    TEAMMATES,
    TEAMMATES_MASK,
    Observation,
    observe,
)
from football_env.params import AWAY, HOME, EnvParams
from football_env.state import make_state
from football_env.teams import Team, make_team
from football_env.vector_env import VectorFootballEnv
from mappo.algorithm.players import BotPlayer
from mappo.evaluation.filters import (
    keep_nearest_to_ball,
    nearest_to_ball,
    others_index,
    positions_from_global,
)
from mappo.evaluation.games import play_episode


def test_others_index_lists_teammates_in_shirt_order() -> None:
    assert others_index(3).tolist() == [[1, 2], [0, 2], [0, 1]]
    assert others_index(1).shape == (1, 0)


# One game, a team of 3 against 2, ball at the origin. Distances to the ball:
#   team      p0 (1, 0): 1    p1 (0, 3): 3    p2 (5, 0): 5
#   opponents o0 (0, -2): 2   o1 (4, 3): 5
BALL_POS = np.array([[0.0, 0.0]])
TEAM_POS = np.array([[[1.0, 0.0], [0.0, 3.0], [5.0, 0.0]]])
OPP_POS = np.array([[[0.0, -2.0], [4.0, 3.0]]])


def all_visible_obs() -> Observation:
    """Features all 1 and every mask 1, [1, 3, ...] (the filter only multiplies)."""
    return {
        SELF: np.ones((1, 3, 9), np.float32),
        BALL: np.ones((1, 3, 5), np.float32),
        TEAMMATES: np.ones((1, 3, 2, 8), np.float32),
        TEAMMATES_MASK: np.ones((1, 3, 2), np.float32),
        OPPONENTS: np.ones((1, 3, 2, 8), np.float32),
        OPPONENTS_MASK: np.ones((1, 3, 2), np.float32),
    }


def filtered(obs: Observation, k: int) -> Observation:
    return keep_nearest_to_ball(obs, ball_pos=BALL_POS, team_pos=TEAM_POS, opp_pos=OPP_POS, k=k)


def test_the_k_nearest_others_stay_visible() -> None:
    obs = all_visible_obs()
    out = filtered(obs, 2)
    # p0's others: teammates p1 (3), p2 (5); opponents o0 (2), o1 (5) -> o0 and p1.
    # p1's others: p0 (1), p2 (5); o0 (2), o1 (5) -> p0 and o0.
    # p2's others: p0 (1), p1 (3); o0 (2), o1 (5) -> p0 and o0.
    assert out[TEAMMATES_MASK][0].tolist() == [[1, 0], [1, 0], [1, 0]]
    assert out[OPPONENTS_MASK][0].tolist() == [[1, 0], [1, 0], [1, 0]]
    # hidden entities have all-zero features, kept ones are untouched
    assert out[TEAMMATES][0, :, 1].tolist() == [[0.0] * 8] * 3
    assert out[TEAMMATES][0, :, 0].tolist() == [[1.0] * 8] * 3
    assert out[OPPONENTS][0, :, 1].sum() == 0.0
    assert out[SELF] is obs[SELF]
    assert out[BALL] is obs[BALL]
    assert obs[TEAMMATES_MASK].sum() == 6  # the input is not changed


def test_ties_go_to_teammates_then_shirt_order() -> None:
    out = filtered(all_visible_obs(), 3)
    # p0: o0 (2), p1 (3), then p2 and o1 both at 5: the teammate p2 comes first.
    assert out[TEAMMATES_MASK][0, 0].tolist() == [1, 1]
    assert out[OPPONENTS_MASK][0, 0].tolist() == [1, 0]


def test_the_filter_only_hides() -> None:
    obs = all_visible_obs()
    obs[OPPONENTS_MASK][0, 1, 0] = 0.0  # p1 does not see o0, which is among its 2 nearest
    obs[OPPONENTS][0, 1, 0] = 0.0
    out = filtered(obs, 2)
    assert out[OPPONENTS_MASK][0, 1].tolist() == [0, 0]  # o0 stays unseen, o1 is not shown
    assert out[TEAMMATES_MASK][0, 1].tolist() == [1, 0]  # p0
    assert obs[OPPONENTS_MASK][0, 0].tolist() == [1, 1]  # the input is not changed


def test_k_zero_hides_everyone_and_a_large_k_changes_nothing() -> None:
    none = filtered(all_visible_obs(), 0)
    assert none[TEAMMATES_MASK].sum() == 0
    assert none[OPPONENTS_MASK].sum() == 0
    every = filtered(all_visible_obs(), 4)
    for key, value in all_visible_obs().items():
        np.testing.assert_array_equal(every[key], value)
    with pytest.raises(ValueError, match="k must be"):
        filtered(all_visible_obs(), -1)
    with pytest.raises(ValueError, match="k must be"):
        nearest_to_ball(-1)


@pytest.mark.parametrize("team", [HOME, AWAY])
def test_positions_come_from_the_global_state_in_the_canonical_frame(team: int) -> None:
    params = EnvParams(team_sizes=(2, 3))
    pos = np.array([[-10.0, 5.0], [-20.0, -7.0], [10.0, 1.0], [30.0, -30.0], [45.0, 20.0]])
    state = make_state(params, pos=pos, heading=np.zeros(5), ball_pos=np.array([3.0, -4.0]))
    _, glob = observe(state, params, team)
    ball, own, opponents = positions_from_global(glob)
    sign = 1.0 if team == HOME else -1.0  # the away team's frame is the world turned by pi
    own_slice, opp_slice = params.team_slice(team), params.team_slice(1 - team)
    np.testing.assert_allclose(ball[0], sign * np.array([3.0, -4.0]), atol=1e-4)
    np.testing.assert_allclose(own[0], sign * pos[own_slice], atol=1e-4)
    np.testing.assert_allclose(opponents[0], sign * pos[opp_slice], atol=1e-4)


class Spy(BotPlayer):
    """A bot that records how many others each player sees."""

    def __init__(self, team: Team) -> None:
        super().__init__(team)
        self.visible: list[np.ndarray] = []

    def act(self, obs: Observation, starts: np.ndarray) -> np.ndarray:
        self.visible.append(obs[TEAMMATES_MASK].sum(-1) + obs[OPPONENTS_MASK].sum(-1))
        return super().act(obs, starts)


def test_in_play_each_player_sees_at_most_k_others() -> None:
    params = EnvParams(team_sizes=(4, 4), episode_length=30, shaping=False)
    env = VectorFootballEnv(3, params, copy=False)
    home = Spy(make_team("naive", params, HOME))
    away = Spy(make_team("naive", params, AWAY))
    play_episode(env, (home, away), seed=0, filters=(nearest_to_ball(2), None))
    seen_home = np.stack(home.visible)  # [T, B, 4]
    seen_away = np.stack(away.visible)
    assert seen_home.max() <= 2
    assert seen_away.max() > 2  # unfiltered: up to 7 others are in sight
    assert seen_home.shape == (30, 3, 4)
