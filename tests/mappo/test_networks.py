"""Policy and critic: invariances, masking, dynamic team sizes, LSTM resets, tanh-Gaussian math."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from football_env import core
from football_env.observation import (
    BALL,
    G_OPPONENTS,
    G_TEAM,
    OPPONENTS,
    OPPONENTS_MASK,
    SELF,
    TEAMMATES,
    TEAMMATES_MASK,
    observe,
)
from football_env.params import HOME, EnvParams
from mappo.config.learning import NetworkConfig
from mappo.networks import Critic, Policy, merge_leading, starts_from_dones, to_torch
from mappo.networks import distributions as dist
from mappo.networks.blocks import EntityAttention, masked_mean_max

ENCODERS = ("attention", "feedforward")
Tensors = dict[str, torch.Tensor]


def play(team_sizes: tuple[int, int], *, num_games: int = 3, steps: int = 6, seed: int = 0):
    """Real home-team observations `[M, ...]` and global state `[B, ...]` after random play."""
    params = EnvParams(team_sizes=team_sizes)
    state = core.reset(params, num_games, seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        actions = rng.uniform(-1, 1, size=(num_games, params.num_players, 2))
        state, _ = core.step(state, actions, params)
    obs, glob = observe(state, params, HOME)
    return merge_leading(to_torch(obs), dims=2), to_torch(glob)


def build(encoder: str, seed: int = 0, **overrides) -> tuple[Policy, Critic]:
    """Seeded networks; the policy's mean head gets gain 1 (not 0.01) so that differences in
    its core show in the actions at a testable size."""
    torch.manual_seed(seed)
    config = NetworkConfig(encoder=encoder, **overrides)  # type: ignore[arg-type]
    policy = Policy(config)
    torch.nn.init.orthogonal_(policy.mean_head.weight, gain=1.0)
    return policy, Critic(config)


def greedy(policy: Policy, obs: Tensors) -> tuple[torch.Tensor, torch.Tensor]:
    """Deterministic action and its log-prob from a fresh state."""
    state = policy.initial_state(obs[SELF].shape[0])
    action, log_prob, _ = policy.act(obs, state, deterministic=True)
    return action, log_prob


def stack(steps: list[Tensors]) -> Tensors:
    return {key: torch.stack([step[key] for step in steps]) for key in steps[0]}


def test_entity_attention_equals_torch_multihead_attention():
    torch.manual_seed(0)
    embed, heads = 16, 4
    ours = EntityAttention(embed, heads).double()
    reference = torch.nn.MultiheadAttention(embed, heads, batch_first=True).double()
    with torch.no_grad():
        for parameter in ours.parameters():
            parameter.normal_(0.0, 0.5)
        reference.in_proj_weight.copy_(
            torch.cat([ours.q_proj.weight, ours.k_weight, ours.v_proj.weight])
        )
        # any key bias gives the same result: it adds a constant to each softmax row
        key_bias = torch.randn(embed, dtype=torch.float64)
        reference.in_proj_bias.copy_(torch.cat([ours.q_proj.bias, key_bias, ours.v_proj.bias]))
        reference.out_proj.weight.copy_(ours.out_proj.weight)
        reference.out_proj.bias.copy_(ours.out_proj.bias)
    query = torch.randn(5, 3, embed, dtype=torch.float64)  # [L, Q, E]
    entities = torch.randn(5, 7, embed, dtype=torch.float64)  # [L, K, E]
    visible = torch.rand(5, 7) < 0.5
    visible[:, 0] = True
    expected, _ = reference(query, entities, entities, key_padding_mask=~visible)
    torch.testing.assert_close(ours(query, entities, visible), expected)


def test_masked_mean_max_hand_case():
    # visible rows of set 0: [1, 4] and [3, −2] → mean [2, 1], max [3, 4]; set 1: only [0, 5]
    embeddings = torch.tensor([[[1.0, 4.0], [9.0, 9.0], [3.0, -2.0]], [[0.0, 5.0], [7, 7], [8, 8]]])
    visible = torch.tensor([[True, False, True], [True, False, False]])
    mean, maximum = masked_mean_max(embeddings, visible)
    torch.testing.assert_close(mean, torch.tensor([[2.0, 1.0], [0.0, 5.0]]))
    torch.testing.assert_close(maximum, torch.tensor([[3.0, 4.0], [0.0, 5.0]]))


@pytest.mark.parametrize("encoder", ENCODERS)
def test_critic_values_follow_team_permutation_and_ignore_opponent_order(encoder):
    _, critic = build(encoder)
    _, glob = play((3, 4))
    values = critic(glob)  # [B, 3]
    team_perm, opp_perm = torch.tensor([2, 0, 1]), torch.tensor([3, 1, 0, 2])
    permuted = dict(glob, **{G_TEAM: glob[G_TEAM][:, team_perm]})
    torch.testing.assert_close(critic(permuted), values[:, team_perm], atol=1e-5, rtol=0)
    permuted = dict(glob, **{G_OPPONENTS: glob[G_OPPONENTS][:, opp_perm]})
    torch.testing.assert_close(critic(permuted), values, atol=1e-5, rtol=0)
    torch.testing.assert_close(critic.team_value(glob), values.mean(dim=-1))
    # the players of a team get different values (the query is their own row)
    assert values.std(dim=-1).min() > 0


@pytest.mark.parametrize("encoder", ENCODERS)
def test_critic_keeps_leading_axes(encoder):
    _, critic = build(encoder)
    _, glob = play((2, 2), num_games=6)
    steps_by_games = {key: value.reshape(2, 3, *value.shape[1:]) for key, value in glob.items()}
    torch.testing.assert_close(critic(steps_by_games), critic(glob).reshape(2, 3, 2))


@pytest.mark.parametrize("encoder", ENCODERS)
def test_policy_ignores_entity_order(encoder):
    policy, _ = build(encoder)
    obs, _ = play((4, 3), num_games=4)
    action, log_prob = greedy(policy, obs)
    team_perm, opp_perm = torch.tensor([1, 2, 0]), torch.tensor([2, 0, 1])
    permuted = dict(
        obs,
        **{
            TEAMMATES: obs[TEAMMATES][:, team_perm],
            TEAMMATES_MASK: obs[TEAMMATES_MASK][:, team_perm],
            OPPONENTS: obs[OPPONENTS][:, opp_perm],
            OPPONENTS_MASK: obs[OPPONENTS_MASK][:, opp_perm],
        },
    )
    permuted_action, permuted_log_prob = greedy(policy, permuted)
    torch.testing.assert_close(permuted_action, action, atol=1e-5, rtol=0)
    torch.testing.assert_close(permuted_log_prob, log_prob, atol=1e-5, rtol=0)


@pytest.mark.parametrize("encoder", ENCODERS)
def test_masked_entities_do_not_change_the_policy(encoder):
    policy, _ = build(encoder)
    obs, _ = play((11, 11), num_games=2)
    # Hide one more opponent per player, so every player has a visible entity masked too.
    obs[OPPONENTS_MASK][:, 0] = 0.0
    masks = torch.cat([obs[TEAMMATES_MASK], obs[OPPONENTS_MASK]], dim=1)
    assert (masks == 0).any(dim=1).all()
    assert (masks == 1).any()
    action, log_prob = greedy(policy, obs)
    noise = torch.randn_like
    changed = dict(
        obs,
        **{
            TEAMMATES: torch.where(
                obs[TEAMMATES_MASK][..., None] > 0, obs[TEAMMATES], noise(obs[TEAMMATES])
            ),
            OPPONENTS: torch.where(
                obs[OPPONENTS_MASK][..., None] > 0, obs[OPPONENTS], noise(obs[OPPONENTS])
            ),
        },
    )
    changed_action, changed_log_prob = greedy(policy, changed)
    torch.testing.assert_close(changed_action, action, atol=1e-6, rtol=0)
    torch.testing.assert_close(changed_log_prob, log_prob, atol=1e-6, rtol=0)
    torch.testing.assert_close(policy.features(changed), policy.features(obs), atol=1e-6, rtol=0)
    # ...whereas a visible entity does matter.
    visible = dict(obs, **{OPPONENTS: obs[OPPONENTS] + (obs[OPPONENTS_MASK][..., None] > 0)})
    assert not torch.allclose(policy.features(visible), policy.features(obs), atol=1e-3)


@pytest.mark.parametrize("encoder", ENCODERS)
@pytest.mark.parametrize("team_sizes", [(1, 1), (3, 2)])
def test_nothing_visible_gives_finite_outputs_and_gradients(encoder, team_sizes):
    policy, critic = build(encoder)
    obs, glob = play(team_sizes)
    obs[TEAMMATES_MASK].zero_()
    obs[OPPONENTS_MASK].zero_()
    obs[TEAMMATES].zero_()
    obs[OPPONENTS].zero_()
    obs[BALL].zero_()
    num_players = obs[SELF].shape[0]
    action, log_prob, (h, c) = policy.act(obs, policy.initial_state(num_players))
    assert torch.isfinite(action).all()
    assert torch.isfinite(log_prob).all()
    assert torch.isfinite(h).all()
    assert torch.isfinite(c).all()
    sequence = stack([obs, obs])
    log_probs, entropy = policy.evaluate_actions(
        sequence,
        torch.stack([action, action]),
        policy.initial_state(num_players),
        torch.zeros(2, num_players),
    )
    (log_probs.sum() + entropy.sum() + critic(glob).sum()).backward()
    for module in (policy, critic):
        for name, parameter in module.named_parameters():
            assert parameter.grad is None or torch.isfinite(parameter.grad).all(), name


@pytest.mark.parametrize("encoder", ENCODERS)
def test_weights_built_at_2v2_run_at_any_team_size(encoder):
    policy, critic = build(encoder)
    obs, glob = play((2, 2))
    policy.act(obs, policy.initial_state(obs[SELF].shape[0]))
    for team_sizes in [(11, 11), (1, 1), (3, 5), (1, 4)]:
        obs, glob = play(team_sizes, num_games=2)
        num_players = 2 * team_sizes[0]
        assert obs[TEAMMATES].shape == (num_players, team_sizes[0] - 1, 8)
        action, log_prob, (h, c) = policy.act(obs, policy.initial_state(num_players))
        assert action.shape == (num_players, 2)
        assert log_prob.shape == (num_players,)
        assert h.shape == c.shape == (2, num_players, policy.config.lstm_size)
        assert action.abs().max() < 1
        assert torch.isfinite(log_prob).all()
        values = critic(glob)
        assert values.shape == (2, team_sizes[0])
        assert torch.isfinite(values).all()
        log_probs, entropy = policy.evaluate_actions(
            stack([obs] * 3),
            action.expand(3, -1, -1),
            policy.initial_state(num_players),
            torch.zeros(3, num_players),
        )
        assert log_probs.shape == entropy.shape == (3, num_players)


def test_initial_state_is_zero_and_sized():
    policy, _ = build("attention", lstm_size=32)
    h, c = policy.initial_state(5)
    assert h.shape == c.shape == (2, 5, 32)
    assert not h.any()
    assert not c.any()


def observations(num_steps: int, team_sizes=(2, 3), num_games: int = 2) -> list[Tensors]:
    return [play(team_sizes, num_games=num_games, steps=t, seed=t)[0] for t in range(num_steps)]


def step_by_step(policy: Policy, sequence: list[Tensors], starts: torch.Tensor, state):
    """`forward` one step at a time: means `[T, M, 2]` and the final state."""
    means = []
    for obs, start in zip(sequence, starts, strict=True):
        mean, state = policy(stack([obs]), state, start[None])
        means.append(mean[0])
    return torch.stack(means), state


@pytest.mark.parametrize("encoder", ENCODERS)
def test_two_single_steps_equal_one_sequence_of_two(encoder):
    policy, _ = build(encoder)
    sequence = observations(2)
    num_players = sequence[0][SELF].shape[0]
    starts = torch.zeros(2, num_players)
    fresh = policy.initial_state(num_players)
    step_means, (step_h, step_c) = step_by_step(policy, sequence, starts, fresh)
    means, (h, c) = policy(stack(sequence), fresh, starts)
    torch.testing.assert_close(means, step_means, atol=1e-6, rtol=0)
    torch.testing.assert_close(h, step_h, atol=1e-6, rtol=0)
    torch.testing.assert_close(c, step_c, atol=1e-6, rtol=0)
    # `act` carries the same state: its greedy actions are tanh of these means
    state = fresh
    for t, obs in enumerate(sequence):
        action, _, state = policy.act(obs, state, deterministic=True)
        torch.testing.assert_close(action, torch.tanh(means[t]), atol=1e-6, rtol=0)
    # the state matters: step 1 differs from the same observation seen fresh
    fresh_mean, _ = policy(stack(sequence[1:]), fresh, starts[1:])
    assert not torch.allclose(means[1], fresh_mean[0], atol=1e-3)


def test_episode_start_resets_to_fresh_state():
    policy, _ = build("attention")
    sequence = observations(2)
    num_players = sequence[0][SELF].shape[0]
    no_starts = torch.zeros(2, num_players)
    fresh = policy.initial_state(num_players)
    _, warm = policy(stack(sequence), fresh, no_starts)  # a state from mid-episode
    # starts[0] = 1 zeroes the warm state: same as starting from zeros
    starts = no_starts.clone()
    starts[0] = 1
    torch.testing.assert_close(
        policy(stack(sequence), warm, starts)[0], policy(stack(sequence), fresh, no_starts)[0]
    )
    # starts[1] = 1 for the first player only: its step 1 is the first step of an episode
    starts = no_starts.clone()
    starts[1, 0] = 1
    means, _ = policy(stack(sequence), warm, starts)
    alone, _ = policy(stack(sequence[1:]), fresh, no_starts[1:])
    torch.testing.assert_close(means[1, 0], alone[0, 0])
    assert not torch.allclose(means[1, 1:], alone[0, 1:], atol=1e-3)
    # `act` resets the same way
    action, _, _ = policy.act(sequence[1], warm, starts=starts[1], deterministic=True)
    torch.testing.assert_close(action[0], torch.tanh(alone[0, 0]))


@pytest.mark.parametrize("encoder", ENCODERS)
def test_sequence_matches_step_by_step_with_scattered_resets(encoder):
    policy, _ = build(encoder)
    sequence = observations(7)
    num_players = sequence[0][SELF].shape[0]
    generator = torch.Generator().manual_seed(3)
    starts = (torch.rand(7, num_players, generator=generator) < 0.25).float()
    assert starts[1:].any(dim=1).sum() >= 2  # several cuts of the sequence
    start_state = (
        torch.randn(2, num_players, 128, generator=generator),
        torch.randn(2, num_players, 128, generator=generator),
    )
    step_means, step_state = step_by_step(policy, sequence, starts, start_state)
    means, final_state = policy(stack(sequence), start_state, starts)
    torch.testing.assert_close(means, step_means, atol=1e-5, rtol=0)
    torch.testing.assert_close(final_state, step_state, atol=1e-5, rtol=0)
    # stochastic `act` step by step, then `evaluate_actions` of its actions: the same log-probs
    state, actions, log_probs = start_state, [], []
    for obs, start in zip(sequence, starts, strict=True):
        action, log_prob, state = policy.act(obs, state, starts=start, generator=generator)
        actions.append(action)
        log_probs.append(log_prob)
    evaluated, _ = policy.evaluate_actions(
        stack(sequence), torch.stack(actions), start_state, starts
    )
    torch.testing.assert_close(evaluated, torch.stack(log_probs), atol=1e-5, rtol=0)
    # and of other actions: log-probs move with the mean, not only with the action
    other = torch.rand(7, num_players, 2, generator=generator) * 1.8 - 0.9
    evaluated, _ = policy.evaluate_actions(stack(sequence), other, start_state, starts)
    expected = dist.squashed_log_prob(
        action=other, mean=step_means, log_std=policy.action_log_std()
    )
    torch.testing.assert_close(evaluated, expected, atol=1e-5, rtol=0)


def test_sampled_log_probs_match_evaluate_actions_even_when_saturated():
    policy, _ = build("attention")
    obs, _ = play((3, 3))
    num_players = obs[SELF].shape[0]
    generator = torch.Generator().manual_seed(0)
    for bias in (0.0, 30.0):  # 30: tanh(u) rounds to 1 in float32 and is clamped
        with torch.no_grad():
            policy.mean_head.bias.fill_(bias)
        action, log_prob, _ = policy.act(
            obs, policy.initial_state(num_players), generator=generator
        )
        assert action.abs().max() <= 1 - dist.ACTION_EPS
        evaluated, _ = policy.evaluate_actions(
            stack([obs]),
            action[None],
            policy.initial_state(num_players),
            torch.ones(1, num_players),
        )
        assert torch.isfinite(evaluated).all()
        torch.testing.assert_close(evaluated[0], log_prob)


def test_starts_from_dones():
    # dones = episode ended at t; starts[t] = dones[t - 1], starts[0] = first
    dones = torch.tensor([[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    starts = starts_from_dones(dones=dones, first=torch.tensor([1.0, 0.0]))
    torch.testing.assert_close(starts, torch.tensor([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]]))


def test_merge_leading_is_row_major():
    arrays = {SELF: np.arange(2 * 3 * 4, dtype=np.float32).reshape(2, 3, 4)}
    merged = merge_leading(to_torch(arrays), dims=2)
    assert merged[SELF].shape == (6, 4)
    torch.testing.assert_close(merged[SELF][1 * 3 + 2], torch.from_numpy(arrays[SELF][1, 2]))


def test_squashed_log_prob_hand_case():
    # a = 0.5, mean 0.2, std 0.7: u = atanh 0.5 = 0.549306, z = 0.349306 / 0.7 = 0.499009
    # log N(u) = −z²/2 − log 0.7 − ½ log 2π = −0.124505 + 0.356675 − 0.918939 = −0.686769
    # −log(1 − a²) = −log 0.75 = +0.287682  →  log π(a) = −0.399086 (−0.3990864)
    log_prob = dist.squashed_log_prob(
        action=torch.tensor([0.5], dtype=torch.float64),
        mean=torch.tensor([0.2], dtype=torch.float64),
        log_std=torch.tensor([math.log(0.7)], dtype=torch.float64),
    )
    assert log_prob.item() == pytest.approx(-0.399086, abs=1e-6)
    # two independent dimensions add up
    two = dist.squashed_log_prob(
        action=torch.tensor([0.5, 0.0], dtype=torch.float64),
        mean=torch.tensor([0.2, 0.0], dtype=torch.float64),
        log_std=torch.tensor([math.log(0.7), 0.0], dtype=torch.float64),
    )
    assert two.item() == pytest.approx(-0.399086 - 0.918939, abs=1e-6)


def test_squashed_density_integrates_to_one_and_matches_samples():
    mean = torch.tensor([0.4], dtype=torch.float64)
    log_std = torch.tensor([math.log(0.8)], dtype=torch.float64)
    grid = torch.linspace(-1 + 1e-9, 1 - 1e-9, 200_001, dtype=torch.float64)[:, None]
    density = dist.squashed_log_prob(action=grid, mean=mean, log_std=log_std).exp()
    assert torch.trapezoid(density, grid[:, 0]).item() == pytest.approx(1.0, abs=1e-4)
    # P(0.2 ≤ a ≤ 0.6) from the density vs from 200k samples (std error ≈ 0.001)
    inside = (grid[:, 0] >= 0.2) & (grid[:, 0] <= 0.6)
    probability = torch.trapezoid(density[inside], grid[inside, 0]).item()
    generator = torch.Generator().manual_seed(0)
    samples = dist.squash(
        dist.sample_pre_tanh(mean=mean.expand(200_000, 1), log_std=log_std, generator=generator)
    )
    fraction = ((samples >= 0.2) & (samples <= 0.6)).double().mean().item()
    assert fraction == pytest.approx(probability, abs=0.004)


def test_log_tanh_jacobian_is_stable_and_exact():
    u = torch.tensor([-3.0, -0.5, 0.0, 0.7, 2.0], dtype=torch.float64)
    torch.testing.assert_close(dist.log_tanh_jacobian(u), torch.log(1 - torch.tanh(u) ** 2))
    # far in the tails 1 − tanh² underflows, the stable form gives 2·(log 2 − |u|)
    far = torch.tensor([-40.0, 40.0])
    torch.testing.assert_close(dist.log_tanh_jacobian(far), 2 * (math.log(2) - far.abs()))


def test_sample_entropy_estimates_the_squashed_entropy():
    mean = torch.tensor([0.3, -1.0], dtype=torch.float64)
    log_std = torch.tensor([math.log(0.5), math.log(1.2)], dtype=torch.float64)
    generator = torch.Generator().manual_seed(1)
    pre_tanh = dist.sample_pre_tanh(
        mean=mean.expand(100_000, 2), log_std=log_std, generator=generator
    )
    estimate = -dist.squashed_log_prob_pre_tanh(pre_tanh=pre_tanh, mean=mean, log_std=log_std)
    # numerical −∫ p log p per dimension, summed (the dimensions are independent)
    grid = torch.linspace(-1 + 1e-9, 1 - 1e-9, 200_001, dtype=torch.float64)
    exact = 0.0
    for d in range(2):
        log_p = dist.squashed_log_prob(
            action=grid[:, None], mean=mean[d : d + 1], log_std=log_std[d : d + 1]
        )
        exact += -torch.trapezoid(log_p.exp() * log_p, grid).item()
    assert estimate.mean().item() == pytest.approx(exact, abs=0.02)
    assert exact < dist.gaussian_entropy(log_std=log_std).item()


def test_sample_entropy_mode_has_gradient_to_the_mean():
    policy, _ = build("attention", entropy="sample")
    obs, _ = play((2, 2))
    num_players = obs[SELF].shape[0]
    _, entropy = policy.evaluate_actions(
        stack([obs]),
        torch.zeros(1, num_players, 2),
        policy.initial_state(num_players),
        torch.ones(1, num_players),
    )
    entropy.mean().backward()
    assert policy.mean_head.weight.grad is not None
    assert policy.mean_head.weight.grad.abs().sum() > 0
