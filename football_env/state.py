"""`EnvState`: a batch of B games as one dataclass of arrays with a leading batch axis.

Players are laid out home first, then away: `pos[:, :n_home]` is the home team. The random
state is counter-based and per game (a key and a counter), so game b of a batch evolves exactly
as the same game stepped on its own (`state.take([b])`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from football_env import kernels
from football_env.params import HOME, EnvParams
from football_env.server_model import SERVER_MODEL


@dataclass
class EnvState:
    pos: np.ndarray  # [B, P, 2] float64, world frame
    heading: np.ndarray  # [B, P] float64, radians in [-pi, pi)
    vel: np.ndarray  # [B, P, 2] float64, displacement in the last step
    last_action: np.ndarray  # [B, P, 2] float64, [move, rotate] of the last step
    start_pos: np.ndarray  # [B, P, 2] float64, kick-off position of the current play
    ball_pos: np.ndarray  # [B, 2] float64
    ball_vel: np.ndarray  # [B, 2] float64
    score: np.ndarray  # [B, 2] int64, goals of (home, away) this episode
    t: np.ndarray  # [B] int64, steps played this episode
    rng_key: np.ndarray  # [B] uint64, per-game random key
    rng_counter: np.ndarray  # [B] uint64, draws made so far
    # physics "rcss" only (`football_env.server_model`; untouched by "paper"):
    stamina: np.ndarray  # [B, P, 3] float64, each player's stamina, effort and recovery
    owed_turn: np.ndarray  # [B, P] float64, degrees of rotation asked for and not yet turned

    @property
    def num_games(self) -> int:
        return int(self.pos.shape[0])

    @property
    def num_players(self) -> int:
        return int(self.pos.shape[1])

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays in field order, as every kernel takes them (`kernels.STATE_FIELDS`)."""
        return (
            self.pos,
            self.heading,
            self.vel,
            self.last_action,
            self.start_pos,
            self.ball_pos,
            self.ball_vel,
            self.score,
            self.t,
            self.rng_key,
            self.rng_counter,
            self.stamina,
            self.owed_turn,
        )

    def copy(self) -> EnvState:
        return EnvState(**{f.name: getattr(self, f.name).copy() for f in dataclasses.fields(self)})

    def take(self, games: np.ndarray | list[int] | slice) -> EnvState:
        """A new state holding only `games` (copies)."""
        return EnvState(
            **{f.name: np.array(getattr(self, f.name)[games]) for f in dataclasses.fields(self)}
        )

    def validate(self, params: EnvParams) -> None:
        """Raise if the arrays do not describe `params`' games."""
        b, p = self.num_games, params.num_players
        expected = {
            "pos": (b, p, 2),
            "heading": (b, p),
            "vel": (b, p, 2),
            "last_action": (b, p, 2),
            "start_pos": (b, p, 2),
            "ball_pos": (b, 2),
            "ball_vel": (b, 2),
            "score": (b, 2),
            "t": (b,),
            "rng_key": (b,),
            "rng_counter": (b,),
            "stamina": (b, p, 3),
            "owed_turn": (b, p),
        }
        for name, shape in expected.items():
            value = getattr(self, name)
            if value.shape != shape:
                raise ValueError(f"state.{name} has shape {value.shape}, expected {shape}")


def mirror(state: EnvState, params: EnvParams) -> tuple[EnvState, EnvParams]:
    """The same games seen with the teams swapped: rotated by pi about the centre spot.

    Returns the mirrored state and the params with the team sizes swapped. The home team of
    the result is the away team of `state`.
    """
    home, away = params.team_sizes
    order = np.r_[home : home + away, 0:home]
    heading = state.heading[:, order] + np.pi
    heading = np.where(heading >= np.pi, heading - 2 * np.pi, heading)
    mirrored = EnvState(
        pos=-state.pos[:, order],
        heading=heading,
        vel=-state.vel[:, order],
        last_action=state.last_action[:, order].copy(),
        start_pos=-state.start_pos[:, order],
        ball_pos=-state.ball_pos,
        ball_vel=-state.ball_vel,
        score=state.score[:, ::-1].copy(),
        t=state.t.copy(),
        rng_key=state.rng_key.copy(),
        rng_counter=state.rng_counter.copy(),
        stamina=state.stamina[:, order].copy(),
        owed_turn=state.owed_turn[:, order].copy(),
    )
    return mirrored, params.replace(team_sizes=(away, home))


def fresh_stamina(num_games: int, num_players: int) -> np.ndarray:
    """`stamina [B, P, 3]` of rested players: the server's stamina_max, effort and recovery 1
    (what the kick-off kernel restores too)."""
    rested = np.array([SERVER_MODEL.stamina_max, SERVER_MODEL.effort_max, 1.0])
    return np.broadcast_to(rested, (num_games, num_players, 3)).copy()


def game_keys(seed: int, num_games: int, first_game: int = 0) -> np.ndarray:
    """Per-game random keys [num_games] for games first_game, first_game + 1, ... of `seed`."""
    keys = kernels.game_keys_kernel(np.uint64(seed % 2**64), first_game + num_games)
    return np.ascontiguousarray(keys[first_game:])


def make_state(
    params: EnvParams,
    *,
    pos: np.ndarray,
    heading: np.ndarray,
    ball_pos: np.ndarray,
    ball_vel: np.ndarray | None = None,
    start_pos: np.ndarray | None = None,
    vel: np.ndarray | None = None,
    last_action: np.ndarray | None = None,
    score: np.ndarray | None = None,
    t: np.ndarray | int = 0,
    seed: int = 0,
) -> EnvState:
    """Build a state from explicit positions, for hand-worked cases, replays and parity checks.

    Arrays may be given for one game (`pos` [P, 2], `heading` [P], `ball_pos` [2]) or for a
    batch (`pos` [B, P, 2], ...).
    """
    pos = np.asarray(pos, dtype=np.float64)
    if pos.ndim == 2:
        pos = pos[None]
    b, p = pos.shape[:2]
    if p != params.num_players:
        raise ValueError(f"pos has {p} players, params expect {params.num_players}")

    def batched(value: np.ndarray | None, shape: tuple[int, ...], dtype: type) -> np.ndarray:
        if value is None:
            return np.zeros((b, *shape), dtype=dtype)
        arr: np.ndarray = np.asarray(value, dtype=dtype)
        return np.broadcast_to(arr, (b, *shape)).copy()

    state = EnvState(
        pos=pos.copy(),
        heading=batched(heading, (p,), np.float64),
        vel=batched(vel, (p, 2), np.float64),
        last_action=batched(last_action, (p, 2), np.float64),
        start_pos=batched(pos if start_pos is None else start_pos, (p, 2), np.float64),
        ball_pos=batched(ball_pos, (2,), np.float64),
        ball_vel=batched(ball_vel, (2,), np.float64),
        score=batched(score, (2,), np.int64),
        t=batched(np.asarray(t), (), np.int64),
        rng_key=game_keys(seed, b),
        rng_counter=np.zeros(b, dtype=np.uint64),
        stamina=fresh_stamina(b, p),
        owed_turn=np.zeros((b, p)),
    )
    state.validate(params)
    return state


__all__ = ["HOME", "EnvState", "make_state", "mirror"]
