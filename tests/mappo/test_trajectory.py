"""`Trajectory`: shapes of a real fragment, the player-row order, starts/dones and `validate`."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from specs import small_spec

from football_env.observation import G_BALL, G_TEAM, OBS_KEYS, SELF
from football_env.params import EnvParams
from mappo.algorithm.learner import Learner
from mappo.algorithm.rollout import RolloutWorker
from mappo.algorithm.trajectory import Trajectory
from mappo.config.learning import NetworkConfig
from mappo.networks import NUM_LSTM_LAYERS

NET = NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16)
NUM_GAMES, TEAM_SIZE = 3, 2
EPISODE, FRAGMENT, CHUNK = 30, 50, 25  # the episode ends inside chunk 1 (step 29)


@pytest.fixture(scope="module")
def fragment() -> Trajectory:
    """The first fragment of a fresh 2v2 self-play worker, 3 games, 50 steps, chunks of 25."""
    params = EnvParams.for_team_size(TEAM_SIZE).replace(episode_length=EPISODE)
    spec = small_spec(
        params,
        network=NET,
        games_per_worker=NUM_GAMES,
        fragment_length=FRAGMENT,
        chunk_length=CHUNK,
    )
    worker = RolloutWorker(spec, index=3)  # seed 3
    learner = Learner(spec, device="cpu")  # seed 0
    worker.set_weights(learner.weights(), version=learner.version)
    (trajectory,), _ = worker.collect()
    return trajectory


def test_shapes_and_dtypes_of_a_collected_fragment(fragment: Trajectory) -> None:
    t, b, m, s = FRAGMENT, NUM_GAMES, NUM_GAMES * TEAM_SIZE, NET.lstm_size
    n_opp = TEAM_SIZE
    expected_obs = {
        "self": (t, m, 9),
        "ball": (t, m, 5),
        "teammates": (t, m, TEAM_SIZE - 1, 8),
        "teammates_mask": (t, m, TEAM_SIZE - 1),
        "opponents": (t, m, n_opp, 8),
        "opponents_mask": (t, m, n_opp),
    }
    assert set(fragment.obs) == set(OBS_KEYS)
    assert {k: v.shape for k, v in fragment.obs.items()} == expected_obs
    assert {k: v.shape for k, v in fragment.global_state.items()} == {
        "ball": (t + 1, b, 5),
        "team": (t + 1, b, TEAM_SIZE, 10),
        "opponents": (t + 1, b, n_opp, 10),
    }
    assert fragment.actions.shape == (t, m, 2)
    assert fragment.log_probs.shape == fragment.rewards.shape == (t, m)
    assert fragment.dones.shape == fragment.starts.shape == (t, b)
    assert fragment.lstm_states.shape == (t // CHUNK, 2, NUM_LSTM_LAYERS, m, s)
    for array in (fragment.actions, fragment.log_probs, fragment.rewards, fragment.lstm_states):
        assert array.dtype == np.float32
    assert all(v.dtype == np.float32 for v in fragment.obs.values())
    assert all(v.dtype == np.float32 for v in fragment.global_state.values())
    assert fragment.dones.dtype == fragment.starts.dtype == np.bool_
    assert (fragment.length, fragment.num_games, fragment.num_players) == (t, b, m)
    assert fragment.agent_steps == t * m
    assert (fragment.chunk_length, fragment.team_size) == (CHUNK, TEAM_SIZE)
    assert (fragment.policy_version, fragment.opponent_id) == (0, "latest")
    assert np.all(np.abs(fragment.actions) < 1.0)
    assert np.all(np.isfinite(fragment.log_probs))


def test_player_rows_are_game_major(fragment: Trajectory) -> None:
    """Row m = b·N + i is player i of game b: its own absolute features in `self` equal row
    (b, i) of the critic's `team` entities (same canonical frame, same normalisation)."""
    t, b, n = FRAGMENT, NUM_GAMES, TEAM_SIZE
    own = fragment.obs[SELF].reshape(t, b, n, 9)
    team = fragment.global_state[G_TEAM][:t]  # [T, B, N, 10]
    # self: x, y, cos h, sin h, last move, last rotate, start x, start y
    # team: x, y, cos h, sin h, (vx, vy), start x, start y, last move, last rotate
    np.testing.assert_allclose(
        own[..., [0, 1, 2, 3, 6, 7]], team[..., [0, 1, 2, 3, 6, 7]], atol=1e-6
    )
    np.testing.assert_allclose(own[..., [4, 5]], team[..., [8, 9]], atol=1e-6)
    # time remaining is per game
    np.testing.assert_allclose(
        own[..., 8], np.repeat(fragment.global_state[G_BALL][:t, :, 4:5], n, 2)
    )
    # the players really differ, so a permuted row order would fail the checks above
    assert not np.allclose(own[:, :, 0, 6:8], own[:, :, 1, 6:8])


def test_actions_show_up_as_the_next_last_action(fragment: Trajectory) -> None:
    """actions[t, b·N + i] is what player (b, i) did: the global state after step t holds it
    as that player's last action, except where the episode restarted."""
    t, b, n = FRAGMENT, NUM_GAMES, TEAM_SIZE
    actions = fragment.actions.reshape(t, b, n, 2)
    last = fragment.global_state[G_TEAM][1:, ..., 8:10]  # [T, B, N, 2] after each step
    running = ~fragment.dones  # [T, B]
    np.testing.assert_allclose(last[running], actions[running], atol=1e-6)
    np.testing.assert_array_equal(last[fragment.dones], 0.0)  # kick-off clears it


def test_starts_follow_dones(fragment: Trajectory) -> None:
    # A 30-step episode from a fresh reset ends with step 29; step 30 starts the next one.
    expected_dones = np.zeros((FRAGMENT, NUM_GAMES), dtype=bool)
    expected_dones[EPISODE - 1] = True
    np.testing.assert_array_equal(fragment.dones, expected_dones)
    assert fragment.starts[0].all()
    np.testing.assert_array_equal(fragment.starts[1:], fragment.dones[:-1])
    assert len(fragment.results) == NUM_GAMES


def test_lstm_states_start_at_zero_and_then_carry(fragment: Trajectory) -> None:
    np.testing.assert_array_equal(fragment.lstm_states[0], 0.0)  # a fresh worker
    assert np.abs(fragment.lstm_states[1]).max() > 1e-3  # after 25 steps of play


def test_player_starts_repeat_each_game_flag_per_player() -> None:
    # starts [T=2, B=2] = [[1, 0], [0, 1]] with N = 2 players per game:
    # rows m = 0, 1 belong to game 0 and m = 2, 3 to game 1.
    trajectory = tiny_trajectory(length=2, num_games=2, team_size=2, chunk_length=1)
    trajectory.starts = np.array([[True, False], [False, True]])
    np.testing.assert_array_equal(
        trajectory.player_starts(),
        [[True, True, False, False], [False, False, True, True]],
    )


def tiny_trajectory(
    *, length: int, num_games: int, team_size: int, chunk_length: int
) -> Trajectory:
    """A consistent all-zero trajectory with the 2v2 observation layout."""
    t, b, m = length, num_games, num_games * team_size
    return Trajectory(
        obs={
            "self": np.zeros((t, m, 9), np.float32),
            "opponents_mask": np.zeros((t, m, team_size), np.float32),
        },
        global_state={"ball": np.zeros((t + 1, b, 5), np.float32)},
        actions=np.zeros((t, m, 2), np.float32),
        log_probs=np.zeros((t, m), np.float32),
        rewards=np.zeros((t, m), np.float32),
        dones=np.zeros((t, b), bool),
        truncated=np.zeros((t, b), bool),
        starts=np.zeros((t, b), bool),
        lstm_states=np.zeros((t // chunk_length, 2, NUM_LSTM_LAYERS, m, 4), np.float32),
        chunk_length=chunk_length,
        policy_version=0,
        team_size=team_size,
        opponent_id="latest",
    )


def test_nbytes_counts_every_array_once() -> None:
    # T=4, B=2, N=3 (M=6), chunks of 2, LSTM size 4: float32 arrays take 4 bytes a value,
    # the three bool [T, B] arrays 1 byte
    t, b, m, layers = 4, 2, 6, NUM_LSTM_LAYERS
    floats = t * m * 9 + t * m * 3 + (t + 1) * b * 5 + t * m * 2 + 2 * t * m
    floats += (t // 2) * 2 * layers * m * 4
    trajectory = tiny_trajectory(length=t, num_games=b, team_size=3, chunk_length=2)
    assert trajectory.nbytes == 4 * floats + 3 * t * b


def test_validate_accepts_a_collected_fragment(fragment: Trajectory) -> None:
    fragment.validate()
    tiny_trajectory(length=4, num_games=2, team_size=3, chunk_length=2).validate()


def broken(fragment: Trajectory, name: str) -> Trajectory:
    """`fragment` with one array made inconsistent with the others."""
    t, b, m = fragment.length, fragment.num_games, fragment.num_players
    if name == "log_probs":
        return dataclasses.replace(fragment, log_probs=np.zeros((t, m + 1), np.float32))
    if name == "rewards":
        return dataclasses.replace(fragment, rewards=np.zeros((t - 1, m), np.float32))
    if name == "dones":
        return dataclasses.replace(fragment, dones=np.zeros((t + 1, b), bool))
    if name == "starts":
        return dataclasses.replace(fragment, starts=np.zeros((t, m), bool))
    if name == "team_size":
        return dataclasses.replace(fragment, team_size=TEAM_SIZE + 1)
    if name == "chunk_length":
        return dataclasses.replace(fragment, chunk_length=FRAGMENT // 2 + 1)
    if name == "lstm_chunks":
        return dataclasses.replace(fragment, lstm_states=fragment.lstm_states[:1])
    if name == "obs":
        obs = dict(fragment.obs, self=fragment.obs[SELF][:-1])
        return dataclasses.replace(fragment, obs=obs)
    if name == "global_state":  # T entries instead of T + 1 (no bootstrap state)
        glob = dict(fragment.global_state, ball=fragment.global_state[G_BALL][:-1])
        return dataclasses.replace(fragment, global_state=glob)
    raise AssertionError(name)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("log_probs", "log_probs"),
        ("rewards", "rewards"),
        ("dones", "dones"),
        ("starts", "starts"),
        ("team_size", "player rows"),
        ("chunk_length", "multiple of chunk_length"),
        ("lstm_chunks", "one \\(h, c\\) per chunk"),
        ("obs", "obs\\['self'\\]"),
        ("global_state", "global_state\\['ball'\\]"),
    ],
)
def test_validate_rejects_inconsistent_arrays(
    fragment: Trajectory, name: str, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        broken(fragment, name).validate()


def test_validate_rejects_lstm_states_of_the_wrong_players(fragment: Trajectory) -> None:
    extra = np.zeros_like(fragment.lstm_states[:, :, :, :1])  # one row too many
    wrong = dataclasses.replace(
        fragment, lstm_states=np.concatenate([fragment.lstm_states, extra], axis=3)
    )
    with pytest.raises(ValueError, match="lstm_states"):
        wrong.validate()
