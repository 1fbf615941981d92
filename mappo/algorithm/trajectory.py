"""`Trajectory`: one fragment of experience, the unit that flows from workers to the learner.

A fragment holds T steps of B games from one team's side (the learning team's, and in
both-sides self-play also the other team's). Players of all games form one flat axis of
M = B · N_team rows, row m = b · N_team + i, exactly as the policy saw them in its batched
forward pass. Everything is numpy, so fragments travel through Ray's object store without
copies and without torch in the message.

Values are not stored: the learner evaluates its critic on `global_state` (T + 1 steps, the
last one for bootstrapping) with its current weights.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from league.core import GameResult


@dataclass
class Trajectory:
    obs: dict[str, np.ndarray]  # [T, M, ...] per observation key, float32
    global_state: dict[str, np.ndarray]  # [T + 1, B, ...] per global-state key, float32
    actions: np.ndarray  # [T, M, A] float32, squashed actions as returned by `Policy.act`
    log_probs: np.ndarray  # [T, M] float32, log-probs under the behaviour policy
    rewards: np.ndarray  # [T, M] float32
    dones: np.ndarray  # [T, B] bool, the episode ended with step t
    truncated: np.ndarray  # [T, B] bool, ended but cut short (a server fault): not a real end
    starts: np.ndarray  # [T, B] bool, step t is the first step of an episode
    lstm_states: np.ndarray  # [T // L, 2, layers, M, S] float32, (h, c) before steps 0, L, ...
    chunk_length: int  # L: recurrent minibatch chunks start at multiples of L
    policy_version: int  # learner version of the weights that acted
    team_size: int  # N_team
    opponent_id: str
    results: tuple[GameResult, ...] = field(default=())  # games that ended in this fragment
    mirror: bool = False  # the away side of a both-sides fragment: same games as the home one

    @classmethod
    def empty(
        cls,
        *,
        length: int,
        num_games: int,
        team_size: int,
        obs_shapes: Mapping[str, tuple[int, ...]],
        global_shapes: Mapping[str, tuple[int, ...]],
        lstm: tuple[int, int],
        chunk_length: int,
        action_size: int = 2,
    ) -> Trajectory:
        """Uninitialised arrays for a fragment of `length` steps of `num_games` games that a
        worker fills in step by step (`obs_shapes`: one player's, `global_shapes`: one
        game's; `lstm`: (layers, size)); the fields that describe the fragment as a whole
        (`policy_version`, `opponent_id`, `results`, `mirror`) are set when it is done."""
        t, b, m = length, num_games, num_games * team_size
        layers, size = lstm
        return cls(
            obs={k: np.empty((t, m, *shape), np.float32) for k, shape in obs_shapes.items()},
            global_state={
                k: np.empty((t + 1, b, *shape), np.float32) for k, shape in global_shapes.items()
            },
            actions=np.empty((t, m, action_size), np.float32),
            log_probs=np.empty((t, m), np.float32),
            rewards=np.empty((t, m), np.float32),
            dones=np.empty((t, b), bool),
            truncated=np.empty((t, b), bool),
            starts=np.empty((t, b), bool),
            lstm_states=np.empty((t // chunk_length, 2, layers, m, size), np.float32),
            chunk_length=chunk_length,
            policy_version=-1,
            team_size=team_size,
            opponent_id="",
        )

    @property
    def length(self) -> int:
        return int(self.actions.shape[0])

    @property
    def num_games(self) -> int:
        return int(self.dones.shape[1])

    @property
    def num_players(self) -> int:
        return int(self.actions.shape[1])

    @property
    def agent_steps(self) -> int:
        return self.length * self.num_players

    @property
    def nbytes(self) -> int:
        """Bytes of its arrays: about what the fragment takes in Ray's object store."""
        arrays = [*self.obs.values(), *self.global_state.values()]
        arrays += [self.actions, self.log_probs, self.rewards, self.dones, self.truncated]
        arrays += [self.starts, self.lstm_states]
        return sum(a.nbytes for a in arrays)

    def player_starts(self) -> np.ndarray:
        """`starts` per player row, `[T, M]`."""
        return np.repeat(self.starts, self.team_size, axis=1)

    def validate(self) -> None:
        """Raise `ValueError` if the arrays disagree with each other."""
        t, m = self.length, self.num_players
        b = self.num_games
        if m != b * self.team_size:
            raise ValueError(f"{m} player rows but {b} games x {self.team_size} players")
        expected = {
            "log_probs": (t, m),
            "rewards": (t, m),
            "dones": (t, b),
            "truncated": (t, b),
            "starts": (t, b),
        }
        for name, shape in expected.items():
            if getattr(self, name).shape != shape:
                actual = getattr(self, name).shape
                raise ValueError(f"trajectory.{name} has shape {actual}, expected {shape}")
        if t % self.chunk_length != 0:
            raise ValueError(f"length {t} is not a multiple of chunk_length {self.chunk_length}")
        states = self.lstm_states.shape
        if len(states) != 5 or states[0] != t // self.chunk_length or states[1:4:2] != (2, m):
            raise ValueError(
                f"lstm_states has shape {states}, expected [{t // self.chunk_length}, 2, layers, "
                f"{m}, size] (one (h, c) per chunk and player)"
            )
        for key, value in self.obs.items():
            if value.shape[:2] != (t, m):
                raise ValueError(f"obs[{key!r}] has leading shape {value.shape[:2]}, {(t, m)}")
        for key, value in self.global_state.items():
            if value.shape[:2] != (t + 1, b):
                raise ValueError(f"global_state[{key!r}] leading shape {value.shape[:2]}")
