"""The recurrent policy (paper Fig. 2, left), shared by all players of a team.

    own      = concat(self, ball)                                   # [14]
    features = out_ff(EntityEncoder(own, teammates, opponents, masks))   # [H]
    core     = LSTM(features), 2 layers                             # [S]
    action   = tanh(u), u ~ N(mean_head(core), exp(log_std)²)       # [2] = [move, rotate]

Only visible entities (mask 1) are attended to or pooled; a learned null token makes an empty
or all-masked set safe (see `blocks`). The log-std is state-independent (one learned parameter
per action dimension, as in MAPPO's DiagGaussian); log-probs include the tanh correction (see
`distributions`).

Players are a flat batch `[M, ...]`: a rollout worker merges `[B, N_team]` games × players into
M = B·N_team rows (row-major, m = b·N_team + i) and calls `act` once per team per step.

Episode starts. `starts[t, m] = 1` when step t is the first step of a new episode for player m.
The LSTM state of that player is zeroed *before* step t is processed, in `act` (`starts` of the
current step) and in `evaluate_actions` (`starts` over the sequence). With `dones[t]` = "the
episode ended at step t", `starts[t] = dones[t - 1]` for t ≥ 1 (`starts_from_dones`).

    state = policy.initial_state(M)
    starts = torch.ones(M)
    for t in range(T):
        action, log_prob, state_next = policy.act(obs[t], state, starts=starts)
        ...step the games, store obs[t], action, log_prob, starts...
        state, starts = state_next, done_per_player
    log_probs, entropy = policy.evaluate_actions(obs_seq, actions, state_at_start, starts_seq)
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping

import torch
from torch import nn

from football_env.observation import (
    BALL,
    OPPONENTS,
    OPPONENTS_MASK,
    SELF,
    TEAMMATES,
    TEAMMATES_MASK,
)
from football_env.params import F_BALL, F_ENTITY, F_SELF
from mappo.config.learning import NetworkConfig
from mappo.networks import distributions as dist
from mappo.networks.blocks import EntityEncoder, init_linear, mlp
from mappo.networks.linear import Linear

LSTMState = tuple[torch.Tensor, torch.Tensor]  # (h, c), each [NUM_LSTM_LAYERS, M, lstm_size]
NUM_LSTM_LAYERS = 2
ACTION_SIZE = 2  # [move, rotate]: NetworkConfig.action_size's default (football_env)
MEAN_HEAD_GAIN = 0.01  # small initial means: actions start near 0 and unsaturated


def starts_from_dones(*, dones: torch.Tensor, first: torch.Tensor) -> torch.Tensor:
    """Episode-start flags from episode-end flags.

    dones   # [T, M]  1 where the episode ended at step t
    first   # [M]     1 where step 0 starts an episode
    returns # [T, M]  starts[0] = first, starts[t] = dones[t - 1]
    """
    return torch.cat([first.to(dones.dtype).unsqueeze(0), dones[:-1]], dim=0)


class Policy(nn.Module):
    """π(a | o, h) for one player, batched over players (and steps in `evaluate_actions`).

    Observations are dicts with the `football_env.observation` keys, float tensors:
        self  [..., 9], ball [..., 5], teammates [..., N_team - 1, 8], teammates_mask
        [..., N_team - 1], opponents [..., N_opp, 8], opponents_mask [..., N_opp].
    `...` is `[M]` in `act` and `[T, M]` in `evaluate_actions`. N_team - 1 may be 0.
    """

    def __init__(self, config: NetworkConfig | None = None):
        super().__init__()
        self.config = config = config or NetworkConfig()
        self.encoder = EntityEncoder(
            own_size=F_SELF + F_BALL, team_size=F_ENTITY, opp_size=F_ENTITY, config=config
        )
        hidden = config.hidden_size
        self.out_ff = mlp(self.encoder.out_size, hidden, hidden, config.activation)
        self.lstm = nn.LSTM(hidden, config.lstm_size, num_layers=NUM_LSTM_LAYERS)
        for name, weight in self.lstm.named_parameters():
            if name.startswith("weight"):
                nn.init.orthogonal_(weight)
            else:
                nn.init.zeros_(weight)
        size = config.action_size
        self.mean_head = init_linear(Linear(config.lstm_size, size), gain=MEAN_HEAD_GAIN)
        self.log_std = nn.Parameter(torch.full((size,), float(config.log_std_init)))

    def initial_state(self, num_players: int) -> LSTMState:
        """Zero (h, c), each `[2, num_players, lstm_size]`, on the module's device."""
        weight = self.mean_head.weight
        shape = (NUM_LSTM_LAYERS, num_players, self.config.lstm_size)
        zeros = torch.zeros(shape, dtype=weight.dtype, device=weight.device)
        return zeros, zeros.clone()

    def features(self, obs: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """`out_ff` of the encoded observation: `[..., hidden_size]` for leading axes `[...]`."""
        lead = obs[SELF].shape[:-1]
        own = torch.cat([obs[SELF], obs[BALL]], dim=-1).reshape(-1, 1, F_SELF + F_BALL)
        rows = own.shape[0]
        team = obs[TEAMMATES].reshape(rows, -1, F_ENTITY)  # [L, N_team - 1, 8]
        opponents = obs[OPPONENTS].reshape(rows, -1, F_ENTITY)  # [L, N_opp, 8]
        visible = torch.cat(
            [obs[TEAMMATES_MASK].reshape(rows, -1), obs[OPPONENTS_MASK].reshape(rows, -1)], dim=1
        ).bool()  # [L, N_team - 1 + N_opp]
        encoded = self.encoder(own, team, opponents, visible)[:, 0]  # [L, 2E]
        return self.out_ff(encoded).reshape(*lead, -1)

    def action_log_std(self) -> torch.Tensor:
        """The bounded log-std of the pre-tanh Gaussian, `[2]`."""
        return self.log_std.clamp(dist.LOG_STD_MIN, dist.LOG_STD_MAX)

    def forward(
        self, obs_seq: Mapping[str, torch.Tensor], lstm_state: LSTMState, starts: torch.Tensor
    ) -> tuple[torch.Tensor, LSTMState]:
        """Pre-tanh action means along sequences and the LSTM state after the last step.

        obs_seq     # [T, M, ...] per key
        lstm_state  # (h, c), each [2, M, lstm_size]: the state before step 0
        starts      # [T, M]  1 where step t starts an episode (state zeroed before step t)
        returns     # (mean [T, M, A], (h, c) each [2, M, lstm_size])

        The sequence is cut only where some player starts an episode, so the usual case (all
        fragments start at t = 0) is a single LSTM call.
        """
        features = self.features(obs_seq)  # [T, M, H]
        is_start = starts.bool()  # [T, M]
        cuts = (torch.nonzero(is_start[1:].any(dim=1)).flatten() + 1).tolist()
        bounds = [0, *cuts, features.shape[0]]
        h, c = lstm_state
        outputs = []
        for begin, end in itertools.pairwise(bounds):
            keep = (~is_start[begin]).to(h.dtype)[None, :, None]  # [1, M, 1]
            out, (h, c) = self.lstm(features[begin:end], (h * keep, c * keep))
            outputs.append(out)
        return self.mean_head(torch.cat(outputs, dim=0)), (h, c)

    @torch.no_grad()
    def act(
        self,
        obs: Mapping[str, torch.Tensor],
        lstm_state: LSTMState,
        *,
        starts: torch.Tensor | None = None,
        deterministic: bool = False,
        generator: torch.Generator | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor, LSTMState]:
        """One step for M players: `(action [M, A], log_prob [M], new_lstm_state)`.

        obs         # [M, ...] per key
        lstm_state  # (h, c), each [2, M, lstm_size]
        starts      # [M] or None: 1 where this step starts an episode (state zeroed first)
        Deterministic actions are tanh(mean); `log_prob` is that of the returned action.
        Runs without gradients (rollout inference); `evaluate_actions` is the differentiable path.
        """
        obs_seq = {key: value.unsqueeze(0) for key, value in obs.items()}  # [1, M, ...]
        if starts is None:
            starts = torch.zeros(lstm_state[0].shape[1], device=lstm_state[0].device)
        mean_seq, new_state = self(obs_seq, lstm_state, starts.unsqueeze(0))
        mean = mean_seq[0]  # [M, A]
        log_std = self.action_log_std()
        if deterministic:
            pre_tanh = mean
        else:
            pre_tanh = dist.sample_pre_tanh(mean=mean, log_std=log_std, generator=generator)
        action = dist.squash(pre_tanh)
        log_prob = dist.squashed_log_prob(action=action, mean=mean, log_std=log_std)
        return action, log_prob, new_state

    def evaluate_actions(
        self,
        obs_seq: Mapping[str, torch.Tensor],
        actions: torch.Tensor,
        lstm_state: LSTMState,
        starts: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Log-probs and entropies of stored actions along sequences, with gradients.

        obs_seq     # [T, M, ...] per key
        actions     # [T, M, A]  as returned by `act`
        lstm_state  # (h, c), each [2, M, lstm_size]: the state before step 0
        starts      # [T, M]  1 where step t starts an episode (state zeroed before step t)
        returns     # (log_probs [T, M], entropy [T, M])

        Entropy per `NetworkConfig.entropy`: "gaussian" is the pre-tanh Gaussian entropy,
        "sample" is −log π(ã) of one reparameterised sample ã (see `distributions`).
        """
        mean, _ = self(obs_seq, lstm_state, starts)  # [T, M, A]
        log_std = self.action_log_std()
        log_probs = dist.squashed_log_prob(action=actions, mean=mean, log_std=log_std)
        if self.config.entropy == "sample":
            pre_tanh = dist.sample_pre_tanh(mean=mean, log_std=log_std)
            entropy = -dist.squashed_log_prob_pre_tanh(
                pre_tanh=pre_tanh, mean=mean, log_std=log_std
            )
        else:
            entropy = dist.gaussian_entropy(log_std=log_std).expand(log_probs.shape)
        return log_probs, entropy
