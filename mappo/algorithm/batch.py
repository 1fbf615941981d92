"""Assembling trajectories into one training batch, and cutting it into minibatches.

The policy trains on recurrent chunks: chunk (k, m) is steps [k·L, (k+1)·L) of player row m,
started from the LSTM state the worker stored before step k·L. The critic is feed-forward and
trains on game-steps (t, b), predicting all N_team players' values of that game at once.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from mappo.algorithm.trajectory import Trajectory


@dataclass
class Batch:
    """Trajectories stacked along the player (M) and game (B) axes, as torch tensors."""

    obs: dict[str, torch.Tensor]  # [T, M, ...]
    global_state: dict[str, torch.Tensor]  # [T + 1, B, ...]
    actions: torch.Tensor  # [T, M, 2]
    log_probs: torch.Tensor  # [T, M]
    rewards: torch.Tensor  # [T, M]
    dones: torch.Tensor  # [T, M] float, per player
    truncated: torch.Tensor  # [T, M] float, per player: ended, but cut short
    starts: torch.Tensor  # [T, M] float, per player
    lstm_states: torch.Tensor  # [K, 2, layers, M, S]
    chunk_length: int
    team_size: int

    @property
    def length(self) -> int:
        return int(self.actions.shape[0])

    @property
    def num_players(self) -> int:
        return int(self.actions.shape[1])

    @property
    def num_games(self) -> int:
        return self.num_players // self.team_size


def stack(trajectories: Sequence[Trajectory], device: torch.device) -> Batch:
    """One `Batch` from fragments of equal length, chunking and team size."""
    if not trajectories:
        raise ValueError("no trajectories to stack")
    first = trajectories[0]
    for traj in trajectories:
        same = (traj.length, traj.chunk_length, traj.team_size) == (
            first.length,
            first.chunk_length,
            first.team_size,
        )
        if not same or traj.obs.keys() != first.obs.keys():
            raise ValueError("trajectories of one update need equal length, chunks and teams")

    def cat(arrays: list[np.ndarray], axis: int) -> torch.Tensor:
        return torch.from_numpy(np.concatenate(arrays, axis=axis)).to(device)

    return Batch(
        obs={k: cat([t.obs[k] for t in trajectories], 1) for k in first.obs},
        global_state={
            k: cat([t.global_state[k] for t in trajectories], 1) for k in first.global_state
        },
        actions=cat([t.actions for t in trajectories], 1),
        log_probs=cat([t.log_probs for t in trajectories], 1),
        rewards=cat([t.rewards for t in trajectories], 1),
        dones=cat([np.repeat(t.dones, t.team_size, 1) for t in trajectories], 1).float(),
        truncated=cat([np.repeat(t.truncated, t.team_size, 1) for t in trajectories], 1).float(),
        starts=cat([t.player_starts() for t in trajectories], 1).float(),
        lstm_states=cat([t.lstm_states for t in trajectories], 3),
        chunk_length=first.chunk_length,
        team_size=first.team_size,
    )


def chunk_minibatches(
    batch: Batch, num_minibatches: int, generator: torch.Generator
) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """Shuffled (chunk k, player m) index pairs split into minibatches: [(k [C], m [C]), ...]."""
    num_chunks = batch.length // batch.chunk_length
    order = torch.randperm(num_chunks * batch.num_players, generator=generator)
    ks, ms = order // batch.num_players, order % batch.num_players
    return list(zip(ks.chunk(num_minibatches), ms.chunk(num_minibatches), strict=True))


def gather_chunks(
    tensor: torch.Tensor, ks: torch.Tensor, ms: torch.Tensor, chunk_length: int
) -> torch.Tensor:
    """`tensor` [T, M, ...] at chunks (ks, ms) [C]: `[L, C, ...]`."""
    offsets = torch.arange(chunk_length, device=tensor.device)[:, None]  # [L, 1]
    steps = offsets + ks.to(tensor.device) * chunk_length  # [L, C]
    return tensor[steps, ms.to(tensor.device)[None, :].expand_as(steps)]


def game_minibatches(
    length: int, num_games: int, num_minibatches: int, generator: torch.Generator
) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """Shuffled game-steps (t [G], b [G]) with t < length, split into minibatches."""
    order = torch.randperm(length * num_games, generator=generator)
    ts, bs = order // num_games, order % num_games
    return list(zip(ts.chunk(num_minibatches), bs.chunk(num_minibatches), strict=True))
