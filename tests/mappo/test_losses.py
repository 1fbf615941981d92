"""GAE, the PPO surrogate, the value loss, the value normaliser and explained variance."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from mappo.algorithm.losses import (
    ValueNormalizer,
    explained_variance,
    gae,
    normalize_advantages,
    ppo_clip_loss,
    value_loss,
)
from mappo.config.learning import NetworkConfig, PPOConfig


def column(*values: float) -> torch.Tensor:
    """A `[T, 1]` float64 tensor."""
    return torch.tensor(values, dtype=torch.float64).unsqueeze(1)


def reference_gae(rewards, values, dones, last_value, gamma, lam):
    """Plain Python loop over steps and players."""
    steps, players = rewards.shape
    advantages = np.zeros((steps, players))
    for n in range(players):
        running = 0.0
        for t in reversed(range(steps)):
            next_value = last_value[n] if t == steps - 1 else values[t + 1, n]
            alive = 1.0 - dones[t, n]
            delta = rewards[t, n] + gamma * alive * next_value - values[t, n]
            running = delta + gamma * lam * alive * running
            advantages[t, n] = running
    return advantages, advantages + values


def test_gae_hand_worked_three_steps():
    # gamma = lam = 0.5, r = [1, 0, 2], V = [0.5, 1, 1], V_3 = 2, no dones:
    # δ2 = 2 + 0.5·2 − 1 = 2;  δ1 = 0 + 0.5·1 − 1 = −0.5;  δ0 = 1 + 0.5·1 − 0.5 = 1
    # A2 = 2;  A1 = −0.5 + 0.25·2 = 0;  A0 = 1 + 0.25·0 = 1;  R = A + V = [1.5, 1, 3]
    advantages, returns = gae(
        rewards=column(1, 0, 2),
        values=column(0.5, 1, 1),
        dones=column(0, 0, 0),
        last_value=torch.tensor([2.0], dtype=torch.float64),
        gamma=0.5,
        lam=0.5,
    )
    torch.testing.assert_close(advantages, column(1, 0, 2))
    torch.testing.assert_close(returns, column(1.5, 1, 3))


def test_gae_done_cuts_bootstrapping():
    # As above with the episode ending at t = 1:
    # δ1 = 0 + 0 − 1 = −1 (no V_2), A1 = −1 + 0 (no A2);  A0 = 1 + 0.25·(−1) = 0.75
    # R = [0.75 + 0.5, −1 + 1, 2 + 1] = [1.25, 0, 3]
    advantages, returns = gae(
        rewards=column(1, 0, 2),
        values=column(0.5, 1, 1),
        dones=column(0, 1, 0),
        last_value=torch.tensor([2.0], dtype=torch.float64),
        gamma=0.5,
        lam=0.5,
    )
    torch.testing.assert_close(advantages, column(0.75, -1, 2))
    torch.testing.assert_close(returns, column(1.25, 0, 3))


def test_gae_truncation_zeroes_the_cut_step_and_keeps_the_bootstrap_before_it():
    # As the hand-worked case with the episode cut short at t = 1 (a server fault):
    # δ1 = 0 (masked: its next state belongs to the new game), A1 = 0, nothing flows back;
    # δ0 = 1 + 0.5·V_1 − 0.5 = 1 still bootstraps from V_1 = 1, A0 = 1 + 0.25·0 = 1;
    # t = 2 starts the new episode: A2 = 2. R = [1.5, 1, 3]: the cut step keeps its value.
    advantages, returns = gae(
        rewards=column(1, 0, 2),
        values=column(0.5, 1, 1),
        dones=column(0, 1, 0),
        truncated=column(0, 1, 0),
        last_value=torch.tensor([2.0], dtype=torch.float64),
        gamma=0.5,
        lam=0.5,
    )
    torch.testing.assert_close(advantages, column(1, 0, 2))
    torch.testing.assert_close(returns, column(1.5, 1, 3))


def test_gae_matches_plain_loop_on_random_data():
    rng = np.random.default_rng(0)
    steps, players = 37, 6
    rewards = rng.normal(size=(steps, players))
    values = rng.normal(size=(steps, players))
    dones = (rng.random((steps, players)) < 0.1).astype(np.float64)
    last_value = rng.normal(size=players)
    expected = reference_gae(rewards, values, dones, last_value, gamma=0.99, lam=0.95)
    advantages, returns = gae(
        rewards=torch.from_numpy(rewards),
        values=torch.from_numpy(values),
        dones=torch.from_numpy(dones).bool(),
        last_value=torch.from_numpy(last_value),
        gamma=0.99,
        lam=0.95,
    )
    np.testing.assert_allclose(advantages.numpy(), expected[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(returns.numpy(), expected[1], rtol=1e-12, atol=1e-12)


def test_gae_keeps_trailing_axes():
    rng = np.random.default_rng(1)
    shape = (5, 3, 2)  # [T, B, N_team]
    rewards, values = (torch.from_numpy(rng.normal(size=shape)) for _ in range(2))
    dones = torch.zeros(shape)
    last_value = torch.from_numpy(rng.normal(size=shape[1:]))
    advantages, _ = gae(rewards=rewards, values=values, dones=dones, last_value=last_value)
    flat, _ = gae(
        rewards=rewards.reshape(5, 6),
        values=values.reshape(5, 6),
        dones=dones.reshape(5, 6),
        last_value=last_value.reshape(6),
    )
    torch.testing.assert_close(advantages.reshape(5, 6), flat)


def test_ppo_clip_loss_hand_worked():
    # clip 0.1; (ratio, A): (1.2, 2) clipped → 1.1·2 = 2.2; (1.2, −1) → min(−1.2, −1.1) = −1.2;
    # (0.8, 1) → min(0.8, 0.9) = 0.8; (1.05, 1) inside the range → 1.05.
    # loss = −(2.2 − 1.2 + 0.8 + 1.05) / 4 = −0.7125
    ratios = torch.tensor([1.2, 1.2, 0.8, 1.05], dtype=torch.float64)
    advantages = torch.tensor([2.0, -1.0, 1.0, 1.0], dtype=torch.float64)
    log_probs = ratios.log().requires_grad_(True)
    loss, info = ppo_clip_loss(
        log_probs=log_probs,
        old_log_probs=torch.zeros(4, dtype=torch.float64),
        advantages=advantages,
        clip=0.1,
    )
    assert loss.item() == pytest.approx(-0.7125)
    # d loss / d log r_i = −r_i·A_i / 4 where unclipped, 0 for the clipped first sample.
    loss.backward()
    assert log_probs.grad is not None
    torch.testing.assert_close(
        log_probs.grad, torch.tensor([0.0, 0.3, -0.2, -0.2625], dtype=torch.float64)
    )
    # Three of four ratios are 0.2 away from 1 (> 0.1).
    assert info.clip_fraction.item() == pytest.approx(0.75)
    # (r − 1) − log r: 0.2 − 0.182322 = 0.017678 (twice), −0.2 + 0.223144 = 0.023144,
    # 0.05 − 0.048790 = 0.001210; mean = 0.059710 / 4 = 0.014928
    assert info.approx_kl.item() == pytest.approx(0.0149276, abs=1e-6)


def test_ppo_clip_loss_at_ratio_one_is_minus_mean_advantage():
    advantages = torch.tensor([1.0, -3.0, 0.5])
    log_probs = torch.tensor([-1.0, -2.0, -0.3])
    loss, info = ppo_clip_loss(
        log_probs=log_probs, old_log_probs=log_probs.clone(), advantages=advantages
    )
    assert loss.item() == pytest.approx(0.5)  # −(1 − 3 + 0.5) / 3
    assert info.approx_kl.item() == 0.0
    assert info.clip_fraction.item() == 0.0


def test_value_loss_hand_worked():
    # V = 1.5, V_old = 1, R = 3, clip 0.2: unclipped e = 1.5; clipped V_c = 1.2, e = 1.8.
    values = torch.tensor([1.5], requires_grad=True)
    old, target = torch.tensor([1.0]), torch.tensor([3.0])
    # squared: max(½·1.5², ½·1.8²) = max(1.125, 1.62) = 1.62
    clipped = value_loss(values=values, old_values=old, returns=target, clip=0.2, huber_delta=None)
    assert clipped.item() == pytest.approx(1.62)
    # the clipped term wins and does not depend on V: no gradient
    clipped.backward()
    assert values.grad is not None
    assert values.grad.item() == 0.0
    # Huber with δ = 1: |e| > 1 → δ·(|e| − δ/2): max(1.5 − 0.5, 1.8 − 0.5) = 1.3
    huber = value_loss(values=values, old_values=old, returns=target, clip=0.2, huber_delta=1.0)
    assert huber.item() == pytest.approx(1.3)
    # unclipped: ½·1.5² = 1.125 and Huber 1.0
    plain = value_loss(values=values, old_values=old, returns=target, clip=None, huber_delta=None)
    assert plain.item() == pytest.approx(1.125)
    plain_huber = value_loss(
        values=values, old_values=old, returns=target, clip=None, huber_delta=1.0
    )
    assert plain_huber.item() == pytest.approx(1.0)


def test_value_loss_huber_is_half_square_inside_delta():
    values, target = torch.tensor([0.0, 1.0]), torch.tensor([0.5, -2.0])
    # errors 0.5 and −3 are both within δ = 10: ½·(0.25 + 9) / 2 = 2.3125
    loss = value_loss(values=values, old_values=values, returns=target, clip=None)
    assert loss.item() == pytest.approx(2.3125)


def test_normalize_advantages_hand_worked():
    # mean 2, population std √(2/3) = 0.816497 → ±1/0.816497 = ±1.224745
    out = normalize_advantages(advantages=torch.tensor([1.0, 2.0, 3.0]))
    torch.testing.assert_close(out, torch.tensor([-1.224745, 0.0, 1.224745]))


def test_explained_variance_hand_worked():
    y_true = torch.tensor([1.0, 2.0, 3.0, 4.0])
    assert explained_variance(y_pred=y_true, y_true=y_true) == pytest.approx(1.0)
    assert explained_variance(y_pred=torch.full((4,), 2.5), y_true=y_true) == pytest.approx(0.0)
    # residual [0, 0, 0, −1]: mean −0.25, var (3·0.0625 + 0.5625) / 4 = 0.1875;
    # Var[y_true] = 1.25 → 1 − 0.1875 / 1.25 = 0.85
    y_pred = torch.tensor([1.0, 2.0, 3.0, 5.0])
    assert explained_variance(y_pred=y_pred, y_true=y_true) == pytest.approx(0.85)
    assert math.isnan(explained_variance(y_pred=y_true, y_true=torch.ones(4)))


def test_value_normalizer_first_update_is_batch_statistics():
    # x = [1, 2, 3]: mean 2, E[x²] = 14/3, var = 14/3 − 4 = 2/3 (debiasing undoes 1 − beta)
    norm = ValueNormalizer()
    norm.update(torch.tensor([1.0, 2.0, 3.0]))
    mean, var = norm.mean_var()
    assert mean.item() == pytest.approx(2.0)
    assert var.item() == pytest.approx(2.0 / 3.0)
    x = torch.tensor([2.0, 2.0 + math.sqrt(2.0 / 3.0)])
    torch.testing.assert_close(norm.normalize(x), torch.tensor([0.0, 1.0]))


def test_value_normalizer_converges_to_data_statistics():
    rng = np.random.default_rng(0)
    norm = ValueNormalizer()
    for _ in range(200):
        norm.update(torch.from_numpy(rng.normal(3.0, 2.0, size=1000)).float())
    mean, var = norm.mean_var()
    assert mean.item() == pytest.approx(3.0, abs=0.02)
    assert math.sqrt(var.item()) == pytest.approx(2.0, abs=0.02)
    data = torch.from_numpy(rng.normal(3.0, 2.0, size=10_000)).float()
    normalized = norm.normalize(data)
    assert normalized.mean().item() == pytest.approx(0.0, abs=0.05)
    assert normalized.std().item() == pytest.approx(1.0, abs=0.05)
    torch.testing.assert_close(norm.denormalize(normalized), data)


def test_value_normalizer_small_beta_tracks_a_shift():
    rng = np.random.default_rng(1)
    norm = ValueNormalizer(beta=0.5)
    for _ in range(10):
        norm.update(torch.from_numpy(rng.normal(10.0, 1.0, size=500)))
    for _ in range(30):
        norm.update(torch.from_numpy(rng.normal(-1.0, 0.5, size=500)))
    mean, var = norm.mean_var()
    assert mean.item() == pytest.approx(-1.0, abs=0.05)
    assert math.sqrt(var.item()) == pytest.approx(0.5, abs=0.05)


def test_value_normalizer_variance_floor_and_state_dict():
    norm = ValueNormalizer()
    norm.update(torch.full((8,), 4.0))  # zero variance → floored at 0.01 (std 0.1)
    assert norm.normalize(torch.tensor([4.1])).item() == pytest.approx(1.0)
    restored = ValueNormalizer()
    restored.load_state_dict(norm.state_dict())
    x = torch.tensor([0.0, 4.0, 9.0])
    torch.testing.assert_close(restored.normalize(x), norm.normalize(x))


def test_configs_hold_paper_defaults_and_reject_bad_values():
    config = PPOConfig()
    assert (config.clip, config.epochs) == (0.1, 5)  # the paper's values
    with pytest.raises(ValueError, match="clip"):
        PPOConfig(clip=0.0)
    with pytest.raises(ValueError, match="gamma"):
        PPOConfig(gamma=1.5)
    with pytest.raises(ValueError, match="value_clip"):
        PPOConfig(value_clip=-1.0)
    with pytest.raises(ValueError, match="multiple of num_heads"):
        NetworkConfig(embed_size=30, num_heads=4)
    with pytest.raises(ValueError, match="encoder"):
        NetworkConfig(encoder="transformer")  # type: ignore[arg-type]
