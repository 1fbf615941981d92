"""`Learner`: what one update changes, its metrics, exact continuation from a state dict, the
curriculum and the policy lag; the batch helpers it trains on."""

from __future__ import annotations

import copy
import dataclasses
import io

import numpy as np
import pytest
import torch
from specs import small_spec

from football_env.params import EnvParams
from league import GameResult
from mappo.algorithm import batch as B
from mappo.algorithm import losses
from mappo.algorithm.curriculum import CurriculumConfig
from mappo.algorithm.learner import Learner
from mappo.algorithm.rollout import RolloutWorker
from mappo.algorithm.trajectory import Trajectory
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.logs import metrics as M

NET = NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16)
PPO = PPOConfig(epochs=2, num_minibatches=2)
LOSS_METRICS = sorted(v for k, v in vars(M).items() if k.isupper() and v.startswith("losses/"))
TIMING_METRICS = {M.UPDATE_SECONDS, M.LEARN_AGENT_STEPS_PER_S}
CPU = torch.device("cpu")


@pytest.fixture(scope="module")
def batches() -> list[list[Trajectory]]:
    """Two successive both-sides self-play collections (2v2, 3 games, 50 steps, chunks of 25,
    30-step episodes), two trajectories each."""
    spec = small_spec(
        EnvParams.for_team_size(2).replace(episode_length=30),
        network=NET,
        games_per_worker=3,
        fragment_length=50,
        chunk_length=25,
        both_sides=True,
    )
    worker = RolloutWorker(spec, index=1)  # seed 1
    worker.set_weights(make_learner().weights(), version=0)
    return [worker.collect()[0] for _ in range(2)]


def make_learner(seed: int = 0, init: dict | None = None, **settings) -> Learner:
    """`settings`: other `ExperimentSpec` fields (`curriculum`)."""
    spec = small_spec(network=NET, ppo=PPO, seed=seed, **settings)
    return Learner(spec, device="cpu", init=init)


def parameters(learner: Learner) -> dict[str, torch.Tensor]:
    named = {f"policy.{k}": v for k, v in learner.policy.state_dict().items()}
    named.update({f"critic.{k}": v for k, v in learner.critic.state_dict().items()})
    return {k: v.detach().clone() for k, v in named.items()}


def test_update_changes_weights_and_increments_version(batches) -> None:
    learner = make_learner()
    before = parameters(learner)
    metrics = learner.update(batches[0])
    after = parameters(learner)
    assert learner.version == 1
    for network in ("policy", "critic"):
        changed = [
            k for k in before if k.startswith(network) and not torch.equal(before[k], after[k])
        ]
        assert changed, f"no {network} weight changed"
    steps = sum(t.agent_steps for t in batches[0])  # 2 sides x 50 steps x 6 players
    assert steps == 600
    assert metrics[M.ITERATION] == 1.0
    assert metrics[M.AGENT_STEPS] == 600.0
    assert metrics[M.EPISODES] == 3.0  # 3 games ended (seen from both sides, counted once)
    learner.update(batches[1])
    assert (learner.version, learner.agent_steps) == (2, 1200)


def test_weights_are_a_cpu_copy_of_the_current_policy() -> None:
    learner = make_learner()
    weights = learner.weights()
    assert weights.keys() == learner.policy.state_dict().keys()
    for tensor in weights.values():
        tensor.zero_()
    assert any(v.abs().sum() > 0 for v in learner.policy.state_dict().values())


def test_metrics_are_complete_and_finite(batches) -> None:
    metrics = make_learner().update(batches[0])
    assert len(LOSS_METRICS) == 9
    missing = [name for name in LOSS_METRICS if name not in metrics]
    assert not missing
    assert all(np.isfinite(v) for v in metrics.values())
    # the first update starts on-policy and moves it a little
    assert 0.0 <= metrics[M.APPROX_KL] < 0.05
    assert 0.0 <= metrics[M.CLIP_FRACTION] <= 1.0
    assert metrics[M.VALUE_LOSS] >= 0.0
    assert metrics[M.ENV_SHAPING] == 1.0
    rewards = np.concatenate([t.rewards for t in batches[0]], axis=1)
    assert metrics[M.ENV_RETURN] == pytest.approx(rewards.mean(), rel=1e-5)
    assert metrics[M.ACTION_STD] == pytest.approx(1.0, abs=0.01)  # log_std starts at 0


def test_policy_lag_is_the_mean_version_gap(batches) -> None:
    learner = make_learner()
    assert learner.update(batches[0])[M.POLICY_LAG] == 0.0  # version 0 data at version 0
    # version 1 now: one trajectory from version 0, one from version 1
    mixed = [batches[1][0], dataclasses.replace(batches[1][1], policy_version=1)]
    assert learner.update(mixed)[M.POLICY_LAG] == 0.5
    stale = [dataclasses.replace(t, policy_version=0) for t in batches[1]]
    assert learner.update(stale)[M.POLICY_LAG] == 2.0


def roundtrip(state: dict) -> dict:
    """Through bytes, as a checkpoint file would be, with the strict loader."""
    buffer = io.BytesIO()
    torch.save(state, buffer)
    buffer.seek(0)
    return torch.load(buffer, weights_only=True)


def test_state_dict_continues_exactly(batches) -> None:
    """A learner restored from a state dict (into a differently seeded one) makes the next
    update bit for bit like the original, minibatch shuffling included."""
    original = make_learner(seed=0)
    original.update(batches[0])
    restored = make_learner(seed=1)
    restored.load_state_dict(roundtrip(original.state_dict()))
    assert (restored.version, restored.agent_steps, restored.episodes) == (1, 600, 3)
    expected = original.update(batches[1])
    metrics = restored.update(batches[1])
    after, restored_after = parameters(original), parameters(restored)
    for key, value in after.items():
        assert torch.equal(value, restored_after[key]), key
    for key in set(expected) - TIMING_METRICS:
        assert metrics[key] == expected[key], key
    assert torch.equal(original.value_norm.running_mean, restored.value_norm.running_mean)
    # the shuffling generator is part of it: another shuffle gives other weights
    reshuffled = make_learner(seed=1)
    reshuffled.load_state_dict(roundtrip(original.state_dict()))
    reshuffled.generator.manual_seed(1234)
    reshuffled.update(batches[1])
    original.update(batches[1])
    assert not torch.equal(reshuffled.policy.mean_head.weight, original.policy.mean_head.weight)


def test_init_starts_from_the_weights_and_nothing_else(batches) -> None:
    trained = make_learner(seed=0)
    trained.update(batches[0])
    fresh = make_learner(seed=1, init=roundtrip(trained.state_dict()))
    for key, value in parameters(trained).items():
        assert torch.equal(parameters(fresh)[key], value), key
    assert torch.equal(fresh.value_norm.running_mean, trained.value_norm.running_mean)
    # counters, optimiser moments and the curriculum start fresh
    assert (fresh.version, fresh.agent_steps, fresh.episodes) == (0, 0, 0)
    assert fresh.policy_opt.state_dict()["state"] == {}
    assert fresh.curriculum.state_dict() == make_learner().curriculum.state_dict()


def test_init_from_other_layer_sizes_fails() -> None:
    wider = Learner(small_spec(network=dataclasses.replace(NET, lstm_size=32)), device="cpu")
    with pytest.raises(RuntimeError, match="size mismatch"):
        make_learner(init=wider.state_dict())


def scored(goals_for: int) -> GameResult:
    return GameResult.from_goals(
        opponent_id="latest", goals_for=goals_for, goals_against=1, policy_version=0
    )


def test_curriculum_switches_shaping_off_and_survives_a_reload(batches) -> None:
    learner = make_learner(curriculum=CurriculumConfig(window=4, threshold=0.75))
    traj = batches[0][0]
    # 3 scoring games: the window of 4 is not full yet
    metrics = learner.update([dataclasses.replace(traj, results=(scored(1),) * 3)])
    assert learner.shaping
    assert (metrics[M.ENV_SHAPING], metrics[M.ENV_SCORING_RATE]) == (1.0, 1.0)
    # a 4th: 4 of 4 scored, 1.0 > 0.75
    metrics = learner.update([dataclasses.replace(traj, results=(scored(2),))])
    assert not learner.shaping
    assert metrics[M.ENV_SHAPING] == 0.0
    restored = make_learner(curriculum=CurriculumConfig(window=4, threshold=0.75))
    restored.load_state_dict(roundtrip(learner.state_dict()))
    assert not restored.shaping
    assert restored.curriculum.scoring_fraction == 1.0
    # off for good, even after games without goals
    metrics = restored.update([dataclasses.replace(traj, results=(scored(0),) * 4)])
    assert not restored.shaping
    assert metrics[M.ENV_SCORING_RATE] == 0.0


def test_explained_variance_compares_the_values_used_for_gae(batches) -> None:
    learner = make_learner()
    critic, value_norm = copy.deepcopy(learner.critic), copy.deepcopy(learner.value_norm)
    batch = B.stack(batches[0], CPU)
    with torch.no_grad():
        values = critic(batch.global_state).reshape(batch.length + 1, -1)  # [T + 1, M]
        raw = value_norm.denormalize(values)
    _, returns = losses.gae(
        rewards=batch.rewards,
        values=raw[:-1],
        dones=batch.dones,
        last_value=raw[-1],
        gamma=PPO.gamma,
        lam=PPO.gae_lambda,
    )
    expected = losses.explained_variance(y_pred=raw[:-1], y_true=returns)
    assert learner.update(batches[0])[M.EXPLAINED_VARIANCE] == pytest.approx(expected, abs=1e-5)


def test_update_rejects_mismatched_trajectories(batches) -> None:
    learner = make_learner()
    short = batches[0][0]
    short = dataclasses.replace(
        short,
        obs={k: v[:25] for k, v in short.obs.items()},
        global_state={k: v[:26] for k, v in short.global_state.items()},
        actions=short.actions[:25],
        log_probs=short.log_probs[:25],
        rewards=short.rewards[:25],
        dones=short.dones[:25],
        truncated=short.truncated[:25],
        starts=short.starts[:25],
        lstm_states=short.lstm_states[:1],
    )
    short.validate()
    with pytest.raises(ValueError, match="equal length"):
        learner.update([batches[0][1], short])
    with pytest.raises(ValueError, match="no trajectories"):
        learner.update([])
    assert learner.version == 0


# -- the batch it trains on ---------------------------------------------------------------


def test_stack_concatenates_players_and_games(batches) -> None:
    home, away = batches[0]
    batch = B.stack([home, away], CPU)
    assert (batch.length, batch.num_players, batch.num_games) == (50, 12, 6)
    np.testing.assert_array_equal(batch.obs["self"][:, 6:].numpy(), away.obs["self"])
    np.testing.assert_array_equal(
        batch.global_state["team"][:, :3].numpy(), home.global_state["team"]
    )
    np.testing.assert_array_equal(batch.lstm_states[:, :, :, 6:].numpy(), away.lstm_states)
    # per-player flags: row b·N + i carries game b's flag
    np.testing.assert_array_equal(batch.dones[:, 2].numpy(), home.dones[:, 1])
    np.testing.assert_array_equal(batch.starts[:, 9].numpy(), away.starts[:, 1])


def test_gather_chunks_by_hand() -> None:
    # tensor[t, m] = 10·t + m, T = 4, M = 3, chunks of L = 2.
    # Chunk (k=1, m=2) is steps 2, 3 of row 2: 22, 32; chunk (k=0, m=0): 0, 10.
    tensor = 10 * torch.arange(4)[:, None] + torch.arange(3)[None, :]
    gathered = B.gather_chunks(tensor, torch.tensor([1, 0]), torch.tensor([2, 0]), 2)
    assert gathered.tolist() == [[22, 0], [32, 10]]


def test_minibatches_cover_every_chunk_and_game_step_once(batches) -> None:
    batch = B.stack(batches[0], CPU)
    generator = torch.Generator().manual_seed(0)
    chunks = B.chunk_minibatches(batch, 3, generator)
    assert len(chunks) == 3
    pairs = [(int(k), int(m)) for ks, ms in chunks for k, m in zip(ks, ms, strict=True)]
    assert sorted(pairs) == [(k, m) for k in range(2) for m in range(12)]
    steps = B.game_minibatches(batch.length, batch.num_games, 4, generator)
    pairs = [(int(t), int(b)) for ts, bs in steps for t, b in zip(ts, bs, strict=True)]
    assert sorted(pairs) == [(t, b) for t in range(50) for b in range(6)]
