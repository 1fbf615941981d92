"""`RolloutWorker`: stored data against an env replay, log-probs against
`Policy.evaluate_actions` from the stored chunk states, game results, opponent switching and
kinds, both sides, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from specs import small_spec

from football_env.observation import G_OPPONENTS, G_TEAM, OBS_KEYS
from football_env.params import AWAY, HOME, EnvParams
from football_env.vector_env import VectorFootballEnv
from league import OpponentChoice, OpponentKind, Weights, handcrafted_id, snapshot_id
from mappo.algorithm.rollout import SELF_PLAY, RolloutWorker
from mappo.algorithm.trajectory import Trajectory
from mappo.config.learning import NetworkConfig
from mappo.logs import metrics as M
from mappo.networks import Policy

NET = NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16)
LAST_MOVE = 8  # feature index of the last move in a global-state entity row
TOLERANCE = 0.05  # > 5 sigma of a constant policy's moves (pre-tanh std e^-5)


def sharp_weights(seed: int = 0) -> Weights:
    """Random policy weights whose action means depend strongly on the LSTM output (mean head
    gain 1 instead of 0.01), so that wrong LSTM states show in the log-probs."""
    torch.manual_seed(seed)
    policy = Policy(NET)
    torch.nn.init.orthogonal_(policy.mean_head.weight, gain=1.0)
    return policy.state_dict()


def constant_weights(move: float) -> Weights:
    """A policy that always plays move ≈ `move`, rotate ≈ 0 (std e^-5 ≈ 0.007 pre-tanh)."""
    policy = Policy(NET)
    with torch.no_grad():
        policy.mean_head.weight.zero_()
        policy.mean_head.bias.copy_(torch.tensor([math.atanh(move), 0.0]))
        policy.log_std.fill_(-5.0)
    return policy.state_dict()


def make_worker(
    *,
    team_size: int = 2,
    episode: int = 30,
    num_games: int = 3,
    fragment: int = 50,
    chunk: int = 25,
    both_sides: bool = False,
    seed: int = 5,
    weights: Weights | None = None,
    shaping: bool = True,
) -> RolloutWorker:
    spec = small_spec(
        EnvParams.for_team_size(team_size).replace(episode_length=episode),
        network=NET,
        games_per_worker=num_games,
        fragment_length=fragment,
        chunk_length=chunk,
        both_sides=both_sides,
    )
    worker = RolloutWorker(spec, index=seed)  # seed `seed` (the spec's is 0)
    worker.set_weights(weights if weights is not None else sharp_weights(), version=4)
    worker.set_shaping(shaping)
    return worker


def bot(name: str) -> OpponentChoice:
    return OpponentChoice(handcrafted_id(name), OpponentKind.HANDCRAFTED, team_name=name)


def test_stored_data_is_what_the_env_produced() -> None:
    """Replaying both sides' stored actions in a fresh env of the same seed reproduces every
    stored observation, global state, reward and done, for each side (both_sides=True)."""
    worker = make_worker(both_sides=True)
    fragments = [worker.collect()[0] for _ in range(2)]  # 100 steps; episodes end at 29, 59, 89
    assert all(len(f) == 2 for f in fragments)
    env = VectorFootballEnv(3, worker.env_params, seed=5)
    out = env.reset(seed=5)
    for home, away in fragments:
        for t in range(home.length):
            for side, traj in ((HOME, home), (AWAY, away)):
                for key in OBS_KEYS:
                    stored = traj.obs[key][t].reshape(out.obs[side][key].shape)
                    np.testing.assert_array_equal(stored, out.obs[side][key])
                for key, value in out.global_state[side].items():
                    np.testing.assert_array_equal(traj.global_state[key][t], value)
            out = env.step(home.actions[t].reshape(3, 2, 2), away.actions[t].reshape(3, 2, 2))
            for side, traj in ((HOME, home), (AWAY, away)):
                np.testing.assert_array_equal(traj.rewards[t].reshape(3, 2), out.reward[side])
                np.testing.assert_array_equal(traj.dones[t], out.done)
        for side, traj in ((HOME, home), (AWAY, away)):
            for key, value in out.global_state[side].items():
                np.testing.assert_array_equal(traj.global_state[key][-1], value)
    # the sides get their own (shaped) rewards, not copies of each other's
    assert not np.allclose(fragments[0][0].rewards, fragments[0][1].rewards)


def evaluate_chunk(
    policy: Policy, traj: Trajectory, k: int, state: np.ndarray | None = None
) -> np.ndarray:
    """Log-probs `[L, M]` of chunk k's stored actions from the stored (or a given) state."""
    span = slice(k * traj.chunk_length, (k + 1) * traj.chunk_length)
    h, c = torch.from_numpy(traj.lstm_states[k] if state is None else state)
    with torch.no_grad():
        log_probs, _ = policy.evaluate_actions(
            {key: torch.from_numpy(traj.obs[key][span]) for key in OBS_KEYS},
            torch.from_numpy(traj.actions[span]),
            (h, c),
            torch.from_numpy(traj.player_starts()[span]).float(),
        )
    return log_probs.numpy()


def test_log_probs_match_evaluate_actions_from_the_stored_chunk_states() -> None:
    """Each chunk re-evaluated from its stored LSTM state gives the stored log-probs. Episodes
    (30 steps) end inside chunks and fragments (50 steps) end mid-episode, so this covers the
    resets at episode starts and the states carried across chunks and fragments."""
    weights = sharp_weights()
    worker = make_worker(weights=weights)
    fragments = [worker.collect()[0][0] for _ in range(3)]
    policy = Policy(NET).eval()
    policy.load_state_dict(weights)
    for traj in fragments:
        for k in range(traj.length // traj.chunk_length):
            np.testing.assert_allclose(
                evaluate_chunk(policy, traj, k), traj.log_probs[k * 25 : (k + 1) * 25], atol=1e-4
            )
    # The check has teeth: from a zero state, the last chunk (steps 125..149 of an episode
    # that began at step 120) gives different log-probs.
    zero = np.zeros_like(fragments[2].lstm_states[1])
    assert (
        np.abs(evaluate_chunk(policy, fragments[2], 1, zero) - fragments[2].log_probs[25:]).max()
        > 1e-2
    )


def test_fragment_start_state_is_the_state_after_the_previous_fragment() -> None:
    weights = sharp_weights()
    worker = make_worker(weights=weights, episode=400)
    first, second = (worker.collect()[0][0] for _ in range(2))
    policy = Policy(NET).eval()
    policy.load_state_dict(weights)
    h, c = torch.from_numpy(first.lstm_states[0])
    with torch.no_grad():
        _, (h, c) = policy(
            {key: torch.from_numpy(first.obs[key]) for key in OBS_KEYS},
            (h, c),
            torch.from_numpy(first.player_starts()).float(),
        )
    np.testing.assert_allclose(second.lstm_states[0], torch.stack([h, c]).numpy(), atol=1e-5)
    assert not second.starts[0].any()  # the episode goes on


def test_episode_ends_give_results_with_the_goals_of_each_game() -> None:
    """Against `naive` with shaping off, a reward of +1 / -1 marks each goal scored / conceded,
    so the stored rewards count every game's goals independently of the results."""
    worker = make_worker(team_size=1, episode=100, num_games=8, fragment=100, shaping=False)
    worker.set_opponent(bot("naive"))
    (traj,), metrics = worker.collect()
    assert set(np.unique(traj.rewards)) <= {-1.0, 0.0, 1.0}
    assert len(traj.results) == 8
    for b, result in enumerate(traj.results):
        assert result.goals_for == int((traj.rewards[:, b] > 0.5).sum())
        assert result.goals_against == int((traj.rewards[:, b] < -0.5).sum())
        expected = 0.5 + 0.5 * np.sign(result.goals_for - result.goals_against)
        assert result.outcome == expected
        assert (result.opponent_id, result.policy_version) == (handcrafted_id("naive"), 4)
    goals_against = [r.goals_against for r in traj.results]
    assert sum(goals_against) > 0  # naive scores against a random policy: the check has teeth
    assert metrics[M.WORKER_GAMES] == 8.0
    assert metrics[M.ENV_GOALS_AGAINST] == pytest.approx(np.mean(goals_against))
    assert metrics[M.ENV_GOALS_FOR] == pytest.approx(np.mean([r.goals_for for r in traj.results]))


def test_no_results_and_no_goal_metrics_before_an_episode_ends() -> None:
    worker = make_worker(episode=400)
    (traj,), metrics = worker.collect()
    assert traj.results == ()
    assert metrics[M.WORKER_GAMES] == 0.0
    assert M.ENV_GOALS_FOR not in metrics


def test_both_sides_results_mirror_each_other() -> None:
    worker = make_worker(team_size=1, episode=50, num_games=4, both_sides=True, shaping=False)
    home, away = worker.collect()[0]
    assert len(home.results) == len(away.results) == 4
    for mine, theirs in zip(home.results, away.results, strict=True):
        assert (mine.goals_for, mine.goals_against) == (theirs.goals_against, theirs.goals_for)
        assert mine.outcome + theirs.outcome == 1.0
    # with shaping off each goal is +1 for one side and -1 for the other
    np.testing.assert_array_equal(home.rewards, -away.rewards)


def test_set_opponent_takes_effect_at_the_next_episode_start_only() -> None:
    """Episodes of 100 steps, fragments of 50: a switch asked for mid-episode waits until the
    fragment that starts the next episode. A both-sides self-play worker shows the switch as
    one trajectory (the bot's side does not learn) instead of two."""
    worker = make_worker(episode=100, both_sides=True)
    assert len(worker.collect()[0]) == 2  # steps 0..49
    worker.set_opponent(bot("random"))
    second, _ = worker.collect()  # steps 50..99, still self-play
    assert len(second) == 2
    assert worker.opponent == SELF_PLAY
    assert [t.opponent_id for t in second] == ["latest", "latest"]
    assert {r.opponent_id for t in second for r in t.results} == {"latest"}
    third, _ = worker.collect()  # steps 100..149: the new episode, against the bot
    assert len(third) == 1
    assert third[0].opponent_id == handcrafted_id("random")
    assert worker.opponent == bot("random")


def last_moves(traj: Trajectory, key: str = G_OPPONENTS) -> np.ndarray:
    """The last moves of the `key` players after every step that did not end in a kick-off
    (an episode end or a goal, which clear them), `[S, N]`. Needs shaping off: then a goal
    is the only non-zero reward."""
    per_game = traj.rewards.reshape(traj.length, traj.num_games, traj.team_size)
    kickoff = traj.dones | (per_game != 0).any(axis=2)  # [T, B]
    return traj.global_state[key][1:][~kickoff][..., LAST_MOVE]


@pytest.mark.parametrize("kind", ["latest", "weights", "handcrafted"])
def test_every_opponent_kind_plays(kind: str) -> None:
    """The learner always plays move ≈ 0.9. LATEST: the opponents play the same; WEIGHTS:
    they play the served weights (move ≈ -0.5); HANDCRAFTED `random`: uniform moves."""
    worker = make_worker(episode=400, fragment=25, weights=constant_weights(0.9), shaping=False)
    if kind == "latest":
        choice, weights = SELF_PLAY, None
    elif kind == "weights":
        choice = OpponentChoice(snapshot_id(3), OpponentKind.WEIGHTS, version=3)
        weights = constant_weights(-0.5)
    else:
        choice, weights = bot("random"), None
    worker.set_opponent(choice, weights)
    (traj,), _ = worker.collect()
    assert traj.opponent_id == choice.opponent_id
    own = last_moves(traj, G_TEAM)
    np.testing.assert_allclose(own, 0.9, atol=TOLERANCE)
    theirs = last_moves(traj)
    if kind == "latest":
        np.testing.assert_allclose(theirs, 0.9, atol=TOLERANCE)
    elif kind == "weights":
        np.testing.assert_allclose(theirs, -0.5, atol=TOLERANCE)
    else:
        assert theirs.std() > 0.3  # uniform in [-1, 1]: std 0.58
        assert np.abs(theirs).max() <= 1.0


def test_weights_opponents_are_cached_by_id_and_version() -> None:
    """(opponent_id, version) names a set of weights for good: the same key keeps the loaded
    weights, a new version loads the new ones."""
    worker = make_worker(episode=25, fragment=25, shaping=False)
    worker.set_opponent(
        OpponentChoice(snapshot_id(3), OpponentKind.WEIGHTS, version=3), constant_weights(-0.5)
    )
    np.testing.assert_allclose(last_moves(worker.collect()[0][0]), -0.5, atol=TOLERANCE)
    worker.set_opponent(
        OpponentChoice(snapshot_id(3), OpponentKind.WEIGHTS, version=3), constant_weights(0.3)
    )
    np.testing.assert_allclose(last_moves(worker.collect()[0][0]), -0.5, atol=TOLERANCE)
    worker.set_opponent(
        OpponentChoice(snapshot_id(3), OpponentKind.WEIGHTS, version=4), constant_weights(0.3)
    )
    np.testing.assert_allclose(last_moves(worker.collect()[0][0]), 0.3, atol=TOLERANCE)


def test_set_weights_updates_the_learning_side_and_the_version() -> None:
    worker = make_worker(episode=25, fragment=25, weights=constant_weights(0.9), shaping=False)
    worker.set_weights(constant_weights(-0.3), version=9)
    (traj,), _ = worker.collect()
    assert traj.policy_version == 9
    np.testing.assert_allclose(last_moves(traj, G_TEAM), -0.3, atol=TOLERANCE)


def test_shaping_switch_reaches_the_env() -> None:
    worker = make_worker(episode=50)
    shaped = worker.collect()[0][0].rewards
    assert not np.isin(shaped, [-1.0, 0.0, 1.0]).all()
    worker.set_shaping(False)
    plain = worker.collect()[0][0].rewards
    assert np.isin(plain, [-1.0, 0.0, 1.0]).all()


def test_errors() -> None:
    worker = RolloutWorker(small_spec(network=NET, games_per_worker=1, fragment_length=25), 0)
    with pytest.raises(RuntimeError, match="set_weights"):
        worker.collect()
    weights_choice = OpponentChoice(snapshot_id(1), OpponentKind.WEIGHTS, version=1)
    with pytest.raises(ValueError, match="needs its weights"):
        worker.set_opponent(weights_choice)
    # a worker's settings are checked by its spec, before there is a worker
    with pytest.raises(ValueError, match="multiple of chunk_length"):
        small_spec(games_per_worker=1, fragment_length=50, chunk_length=20)
    with pytest.raises(ValueError, match="equal team sizes"):
        small_spec(EnvParams(team_sizes=(1, 2)), games_per_worker=1, both_sides=True)


def assert_same_trajectory(a: Trajectory, b: Trajectory) -> None:
    for key in OBS_KEYS:
        np.testing.assert_array_equal(a.obs[key], b.obs[key])
    for key in a.global_state:
        np.testing.assert_array_equal(a.global_state[key], b.global_state[key])
    for field in ("actions", "log_probs", "rewards", "dones", "starts", "lstm_states"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    assert a.results == b.results


@pytest.mark.parametrize("opponent", ["latest", "weights", "random", "teamwork"])
def test_a_saved_worker_continues_its_games_exactly(opponent: str, tmp_path) -> None:
    """Fragments of 20 steps in 30-step episodes: the state is taken mid-episode, with LSTM
    states, bot memory or random stream, and the generator in use. A new worker loaded from
    it (through a weights-only file) plays the same next fragment as the original."""
    if opponent == "latest":
        choice, weights = SELF_PLAY, None
    elif opponent == "weights":
        choice = OpponentChoice(snapshot_id(2), OpponentKind.WEIGHTS, version=2)
        weights = sharp_weights(seed=1)
    else:
        choice, weights = bot(opponent), None
    original = make_worker(episode=30, fragment=20, chunk=10)
    original.set_opponent(choice, weights)
    original.collect()
    path = tmp_path / "worker.pt"
    torch.save(original.state_dict(), path)
    (expected,), _ = original.collect()

    resumed = make_worker(episode=30, fragment=20, chunk=10, seed=99)  # other games entirely
    resumed.load_state_dict(torch.load(path, weights_only=True))
    resumed.set_weights(sharp_weights(), version=4)
    assert resumed.opponent == choice
    (continued,), _ = resumed.collect()
    assert_same_trajectory(continued, expected)
    assert continued.results  # the episode that was under way ended inside this fragment


def test_a_game_cut_short_is_marked_truncated_and_its_result_is_void(cut_short) -> None:
    """Episodes of 30 steps in a 50-step fragment: every game ends at step 29 (index) and
    reports its result; game 0, cut short at step 10 as well, reports nothing for that."""
    worker = make_worker(episode=30, num_games=3, fragment=50)
    worker.env = cut_short(worker.env, at=10)
    (trajectory,), _ = worker.collect()
    assert trajectory.truncated[9].tolist() == [True, False, False]
    assert trajectory.dones[9].tolist() == [True, False, False]
    assert trajectory.truncated.sum() == 1  # the ends at step 30 are real
    assert trajectory.dones[29].all()
    assert len(trajectory.results) == 3  # one per game, from the real ends only
