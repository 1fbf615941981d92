"""`Learner`: the MA-PPO update over batches of trajectories, with versioned weights.

    learner = Learner(spec, device="cpu")       # the run's `ExperimentSpec`
    worker.set_weights(learner.weights(), learner.version)
    metrics = learner.update(trajectories)      # losses/*, train/*, env/*
    state = learner.state_dict()                # everything needed to continue exactly
    learner.load_state_dict(state)              # goes on exactly where `state` was taken
    Learner(spec, init=state)                   # a fresh learner from its weights (`init_from=`)

Advantages: the critic gives one value per player, V(s, i) from the team's global state (see
`mappo.networks.critic`), so each player's GAE uses its own reward, shaping terms included.
Values are computed by the learner from the stored global states with its current weights
(workers carry no critic). With value normalisation the critic predicts normalised values.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from torch import nn

from mappo.algorithm import losses
from mappo.algorithm.batch import Batch, chunk_minibatches, game_minibatches, gather_chunks, stack
from mappo.algorithm.curriculum import ShapingCurriculum
from mappo.algorithm.trajectory import Trajectory
from mappo.config.learning import PPOConfig
from mappo.logs.metrics import (
    ACTION_STD,
    AGENT_STEPS,
    APPROX_KL,
    CLIP_FRACTION,
    ENTROPY,
    ENV_RETURN,
    ENV_SCORING_RATE,
    ENV_SHAPING,
    EPISODES,
    EXPLAINED_VARIANCE,
    GRAD_NORM_CRITIC,
    GRAD_NORM_POLICY,
    ITERATION,
    LEARN_AGENT_STEPS_PER_S,
    LEARNING_RATE,
    POLICY_LAG,
    POLICY_LOSS,
    UPDATE_SECONDS,
    VALUE_LOSS,
)
from mappo.networks.critic import Critic
from mappo.networks.policy import Policy

if TYPE_CHECKING:
    from mappo.config.spec import ExperimentSpec

log = logging.getLogger(__name__)

Weights = dict[str, torch.Tensor]


def default_device() -> torch.device:
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


class Learner:
    def __init__(
        self,
        spec: ExperimentSpec,
        *,
        device: str | torch.device | None = None,
        init: Mapping[str, Any] | None = None,
    ) -> None:
        """The learner of a run: `spec`'s network, PPO settings, curriculum and seed; on
        `device` (CUDA when there is one, if None).

        `init`: a learner `state_dict` (a checkpoint's `learner`) whose policy, critic and
        value normaliser this learner starts from; optimisers, counters and the curriculum
        start fresh (`init_from=` of the trainer: fine-tuning, or a 2v2 team at 11v11)."""
        self.network = spec.network
        self.ppo = spec.ppo
        self.device = torch.device(device) if device is not None else default_device()
        if self.device.type == "cuda" and not torch.cuda.is_available():
            raise RuntimeError(
                f"the learner was given device {self.device} (by config, or by Ray with a GPU) "
                f"but torch {torch.__version__} sees no CUDA device: install a CUDA build of "
                "torch on this node, or keep the learner on the CPU (system.learner_gpu=never, "
                "system.device=cpu)"
            )
        with torch.random.fork_rng(devices=[]):  # seeded weights; the process' RNG untouched
            torch.manual_seed(spec.seed)
            self.policy = Policy(self.network).to(self.device)
            self.critic = Critic(self.network).to(self.device)
        self.value_norm = losses.ValueNormalizer().to(self.device)
        self.policy_opt = _adam(self.policy, self.ppo)
        self.critic_opt = _adam(self.critic, self.ppo)
        self.curriculum = ShapingCurriculum(spec.curriculum)
        self.generator = torch.Generator().manual_seed(spec.seed)
        self.version = 0
        self.agent_steps = 0
        self.episodes = 0
        if init is not None:
            self.load_weights(init)

    # -- weights -------------------------------------------------------------------------

    def weights(self) -> Weights:
        """A CPU copy of the policy's weights of the current `version`."""
        return {k: v.detach().to("cpu", copy=True) for k, v in self.policy.state_dict().items()}

    @property
    def shaping(self) -> bool:
        return self.curriculum.shaping

    # -- update --------------------------------------------------------------------------

    def update(self, trajectories: Sequence[Trajectory], progress: float = 0.0) -> dict[str, float]:
        """One PPO update (epochs × minibatches) on `trajectories`; returns metrics.

        `progress`: the fraction of the run spent (`run_progress`), which sets the step size
        of a scheduled learning rate (`PPOConfig.lr_at`)."""
        begin = time.perf_counter()
        lr = self.ppo.lr_at(progress)
        for optimizer in (self.policy_opt, self.critic_opt):
            for group in optimizer.param_groups:
                group["lr"] = lr
        batch = stack(trajectories, self.device)
        advantages, returns, values, raw_values = self._advantages(batch)
        stats: dict[str, list[float]] = {}
        for _ in range(self.ppo.epochs):
            for ks, ms in chunk_minibatches(batch, self.ppo.num_minibatches, self.generator):
                _extend(stats, self._policy_step(batch, advantages, ks, ms))
            for ts, bs in game_minibatches(
                batch.length, batch.num_games, self.ppo.num_minibatches, self.generator
            ):
                _extend(stats, self._critic_step(batch, returns, values, ts, bs))
        lag = [self.version - t.policy_version for t in trajectories]
        self.version += 1
        results = [r for t in trajectories if not t.mirror for r in t.results]  # each game once
        self.episodes += len(results)
        steps = sum(t.agent_steps for t in trajectories)
        self.agent_steps += steps
        switched = self.curriculum.record(results)
        if switched:
            log.info("reward shaping switched off at version %d", self.version)
        elapsed = time.perf_counter() - begin
        metrics = {key: float(np.mean(values_)) for key, values_ in stats.items()}
        metrics.update(
            {
                ITERATION: float(self.version),
                AGENT_STEPS: float(self.agent_steps),
                EPISODES: float(self.episodes),
                POLICY_LAG: float(np.mean(lag)),
                UPDATE_SECONDS: elapsed,
                LEARN_AGENT_STEPS_PER_S: steps / elapsed,
                LEARNING_RATE: lr,
                ENV_SHAPING: float(self.curriculum.shaping),
                ENV_SCORING_RATE: self.curriculum.scoring_fraction,
                ENV_RETURN: float(batch.rewards.mean()),
                ACTION_STD: float(self.policy.action_log_std().detach().exp().mean()),
                EXPLAINED_VARIANCE: losses.explained_variance(
                    y_pred=raw_values[:-1], y_true=returns
                ),
            }
        )
        return metrics

    @torch.no_grad()
    def _advantages(
        self, batch: Batch
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """GAE advantages and returns `[T, M]`, and the critic's values `[T + 1, M]` as it
        predicts them (normalised with value norm) and in return units (before this batch
        updates the normaliser)."""
        values = self.critic(batch.global_state).reshape(batch.length + 1, -1)  # [T + 1, M]
        raw = self.value_norm.denormalize(values) if self.ppo.value_norm else values
        advantages, returns = losses.gae(
            rewards=batch.rewards,
            values=raw[:-1],
            dones=batch.dones,
            truncated=batch.truncated,
            last_value=raw[-1],
            gamma=self.ppo.gamma,
            lam=self.ppo.gae_lambda,
        )
        if self.ppo.value_norm:
            self.value_norm.update(returns)
        return advantages, returns, values, raw

    def _policy_step(
        self, batch: Batch, advantages: torch.Tensor, ks: torch.Tensor, ms: torch.Tensor
    ) -> dict[str, float]:
        L = batch.chunk_length
        obs = {key: gather_chunks(value, ks, ms, L) for key, value in batch.obs.items()}
        state = batch.lstm_states[ks.to(self.device), :, :, ms.to(self.device)]  # [C, 2, l, S]
        h, c = state[:, 0].transpose(0, 1).contiguous(), state[:, 1].transpose(0, 1).contiguous()
        log_probs, entropy = self.policy.evaluate_actions(
            obs,
            gather_chunks(batch.actions, ks, ms, L),
            (h, c),
            gather_chunks(batch.starts, ks, ms, L),
        )
        adv = gather_chunks(advantages, ks, ms, L)
        if self.ppo.normalize_advantages:
            adv = losses.normalize_advantages(advantages=adv)
        loss, info = losses.ppo_clip_loss(
            log_probs=log_probs,
            old_log_probs=gather_chunks(batch.log_probs, ks, ms, L),
            advantages=adv,
            clip=self.ppo.clip,
        )
        total = loss - self.ppo.entropy_coef * entropy.mean()
        grad_norm = _step(self.policy_opt, self.policy, total, self.ppo.max_grad_norm)
        return {
            POLICY_LOSS: float(loss.detach()),
            ENTROPY: float(entropy.detach().mean()),
            APPROX_KL: float(info.approx_kl),
            CLIP_FRACTION: float(info.clip_fraction),
            GRAD_NORM_POLICY: grad_norm,
        }

    def _critic_step(
        self,
        batch: Batch,
        returns: torch.Tensor,
        values: torch.Tensor,
        ts: torch.Tensor,
        bs: torch.Tensor,
    ) -> dict[str, float]:
        ts, bs = ts.to(self.device), bs.to(self.device)
        state = {key: value[ts, bs] for key, value in batch.global_state.items()}  # [G, ...]
        n = batch.team_size
        rows = bs[:, None] * n + torch.arange(n, device=self.device)  # [G, N]
        target = returns[ts[:, None], rows]  # [G, N]
        if self.ppo.value_norm:
            target = self.value_norm.normalize(target)
        loss = losses.value_loss(
            values=self.critic(state),
            old_values=values[ts[:, None], rows],
            returns=target,
            clip=self.ppo.value_clip,
            huber_delta=self.ppo.huber_delta,
        )
        grad_norm = _step(
            self.critic_opt, self.critic, self.ppo.value_coef * loss, self.ppo.max_grad_norm
        )
        return {VALUE_LOSS: float(loss.detach()), GRAD_NORM_CRITIC: grad_norm}

    # -- checkpoints ---------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly (tensors, numbers, strings, containers)."""
        return {
            "policy": self.policy.state_dict(),
            "critic": self.critic.state_dict(),
            "value_norm": self.value_norm.state_dict(),
            "policy_opt": self.policy_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "curriculum": self.curriculum.state_dict(),
            "generator": self.generator.get_state(),
            "version": self.version,
            "agent_steps": self.agent_steps,
            "episodes": self.episodes,
        }

    def load_weights(self, state: Mapping[str, Any]) -> None:
        """The policy, critic and value normaliser of a learner `state_dict`, nothing else."""
        self.policy.load_state_dict(state["policy"])
        self.critic.load_state_dict(state["critic"])
        self.value_norm.load_state_dict(state["value_norm"])

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.load_weights(state)
        self.policy_opt.load_state_dict(state["policy_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.curriculum.load_state_dict(state["curriculum"])
        self.generator.set_state(state["generator"])
        self.version = int(state["version"])
        self.agent_steps = int(state["agent_steps"])
        self.episodes = int(state["episodes"])


def _adam(module: nn.Module, ppo: PPOConfig) -> torch.optim.Adam:
    """Adam over `module`'s parameters, fused: one kernel for all of them instead of a
    dozen small ops per parameter tensor. A step of the laptop network is 5x faster alone
    (1.8 to 0.34 ms on CPU); a whole update's rate moved within the machine's noise."""
    return torch.optim.Adam(module.parameters(), lr=ppo.lr, eps=ppo.adam_eps, fused=True)


def _step(
    optimizer: torch.optim.Optimizer, module: nn.Module, loss: torch.Tensor, clip: float
) -> float:
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    norm = nn.utils.clip_grad_norm_(module.parameters(), clip, foreach=True)
    optimizer.step()
    return float(norm)


def _extend(stats: dict[str, list[float]], new: Mapping[str, float]) -> None:
    for key, value in new.items():
        stats.setdefault(key, []).append(value)
