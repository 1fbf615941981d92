"""The observation contract: keys, feature layout, gymnasium spaces and `observe`.

Every team sees the game in a canonical frame in which it attacks +x (the away team's view is
the world rotated by pi). Per player, egocentric:

| key              | shape             | features                                                  |
|------------------|-------------------|-----------------------------------------------------------|
| `self`           | `[9]`             | x/50, y/35, cos h, sin h, last move, last rotate,         |
|                  |                   | start x/50, start y/35, time remaining (1 at kick-off)    |
| `ball`           | `[5]`             | visible, ego x/50, ego y/50, ego vx/5, ego vy/5           |
| `teammates`      | `[N_team - 1, 8]` | ego x/50, ego y/50, cos/sin of heading relative to own,   |
|                  |                   | ego vx/2, ego vy/2, last move, last rotate                |
| `teammates_mask` | `[N_team - 1]`    | 1 where inside the 180° cone (ego x > 0), else 0          |
| `opponents`      | `[N_opp, 8]`      | as `teammates`                                            |
| `opponents_mask` | `[N_opp]`         | as `teammates_mask`                                       |

"Ego" vectors are expressed in the player's frame: x along its heading, y to its left.
Entities outside the cone have all-zero features. Teammates are in shirt order without the
player itself; opponents in shirt order.

The critic's global state per team (same canonical frame):

| key         | shape          | features                                                      |
|-------------|----------------|---------------------------------------------------------------|
| `ball`      | `[5]`          | x/50, y/35, vx/5, vy/5, time remaining                        |
| `team`      | `[N_team, 10]` | x/50, y/35, cos h, sin h, vx/2, vy/2, start x/50, start y/35, |
|             |                | last move, last rotate                                        |
| `opponents` | `[N_opp, 10]`  | as `team`                                                     |

Batched arrays add leading `[B, N_team]` (observations) or `[B]` (global state) axes. All of
them, both teams', can also live in one flat float32 block (`block_layout`, `block_views`),
which a compiled kernel takes as one argument instead of eighteen.
"""

from __future__ import annotations

import functools
import math
from typing import Final

import numpy as np
from gymnasium import spaces

from football_env import kernels, observe_kernels
from football_env.params import (
    AWAY,
    F_BALL,
    F_ENTITY,
    F_GLOBAL_BALL,
    F_GLOBAL_ENTITY,
    F_SELF,
    HOME,
    EnvParams,
)
from football_env.state import EnvState

Observation = dict[str, np.ndarray]
GlobalState = dict[str, np.ndarray]

# Observation keys (per player).
SELF: Final = "self"
BALL: Final = "ball"
TEAMMATES: Final = "teammates"
TEAMMATES_MASK: Final = "teammates_mask"
OPPONENTS: Final = "opponents"
OPPONENTS_MASK: Final = "opponents_mask"
OBS_KEYS: Final = (SELF, BALL, TEAMMATES, TEAMMATES_MASK, OPPONENTS, OPPONENTS_MASK)

# Global-state keys (per team).
G_BALL: Final = "ball"
G_TEAM: Final = "team"
G_OPPONENTS: Final = "opponents"
GLOBAL_KEYS: Final = (G_BALL, G_TEAM, G_OPPONENTS)

OBS_DTYPE = np.float32


def player_observation(
    self_: np.ndarray,
    ball: np.ndarray,
    teammates: np.ndarray,
    teammates_mask: np.ndarray,
    opponents: np.ndarray,
    opponents_mask: np.ndarray,
) -> Observation:
    """One player's observation dict from its entries, in `OBS_KEYS` order."""
    return {
        SELF: self_,
        BALL: ball,
        TEAMMATES: teammates,
        TEAMMATES_MASK: teammates_mask,
        OPPONENTS: opponents,
        OPPONENTS_MASK: opponents_mask,
    }


def obs_shapes(params: EnvParams, team: int) -> dict[str, tuple[int, ...]]:
    """Per-player shape of each observation entry of `team`."""
    own, opp = params.team_sizes if team == HOME else params.team_sizes[::-1]
    return {
        SELF: (F_SELF,),
        BALL: (F_BALL,),
        TEAMMATES: (own - 1, F_ENTITY),
        TEAMMATES_MASK: (own - 1,),
        OPPONENTS: (opp, F_ENTITY),
        OPPONENTS_MASK: (opp,),
    }


def global_shapes(params: EnvParams, team: int) -> dict[str, tuple[int, ...]]:
    """Shape of each global-state entry of `team` (one game)."""
    own, opp = params.team_sizes if team == HOME else params.team_sizes[::-1]
    return {
        G_BALL: (F_GLOBAL_BALL,),
        G_TEAM: (own, F_GLOBAL_ENTITY),
        G_OPPONENTS: (opp, F_GLOBAL_ENTITY),
    }


def observation_space(params: EnvParams, team: int) -> spaces.Dict:
    """The gymnasium space of one player's observation."""
    entries: dict[str, spaces.Space] = {}
    for key, shape in obs_shapes(params, team).items():
        if key in (TEAMMATES_MASK, OPPONENTS_MASK):
            entries[key] = spaces.Box(0.0, 1.0, shape=shape, dtype=OBS_DTYPE)
        else:
            entries[key] = spaces.Box(-np.inf, np.inf, shape=shape, dtype=OBS_DTYPE)
    return spaces.Dict(entries)


def action_space() -> spaces.Box:
    """`[move, rotate]` in [-1, 1]²; positive rotate turns clockwise."""
    return spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)


@functools.lru_cache(maxsize=256)
def _batched_shapes(
    params: EnvParams, team: int, num_games: int
) -> tuple[tuple[tuple[str, tuple[int, ...]], ...], tuple[tuple[str, tuple[int, ...]], ...]]:
    n_team = params.team_sizes[team]
    obs = tuple((k, (num_games, n_team, *v)) for k, v in obs_shapes(params, team).items())
    glob = tuple((k, (num_games, *v)) for k, v in global_shapes(params, team).items())
    return obs, glob


def empty_observation(params: EnvParams, team: int, num_games: int) -> Observation:
    """Uninitialised `[B, N_team, ...]` observation arrays of `team`."""
    shapes, _ = _batched_shapes(params, team, num_games)
    return {key: np.empty(shape, dtype=OBS_DTYPE) for key, shape in shapes}


def empty_global_state(params: EnvParams, team: int, num_games: int) -> GlobalState:
    """Uninitialised `[B, ...]` global-state arrays of `team`."""
    _, shapes = _batched_shapes(params, team, num_games)
    return {key: np.empty(shape, dtype=OBS_DTYPE) for key, shape in shapes}


BlockEntry = tuple[str, slice, tuple[int, ...]]  # key, where in the block, batched shape
TeamBlock = tuple[tuple[BlockEntry, ...], tuple[BlockEntry, ...]]  # observation, global state


@functools.lru_cache(maxsize=256)
def block_layout(params: EnvParams, num_games: int) -> tuple[int, tuple[TeamBlock, TeamBlock]]:
    """Where one flat float32 block holds both teams' observations and global states.

    Returns the block's size and, per team (home, away), its observation entries (`OBS_KEYS`
    order) and global-state entries (`GLOBAL_KEYS`), each (key, slice, `[B, ...]` shape): the
    home team's observation, its global state, then the away team's, each entry C-contiguous.
    `observe_kernels.step_observe_block_kernel` writes the same layout.
    """
    at = 0
    teams = []
    for team in (HOME, AWAY):
        parts = []
        for shapes in _batched_shapes(params, team, num_games):
            entries = []
            for key, shape in shapes:
                size = math.prod(shape)
                entries.append((key, slice(at, at + size), shape))
                at += size
            parts.append(tuple(entries))
        teams.append((parts[0], parts[1]))
    return at, (teams[0], teams[1])


def block_views(
    block: np.ndarray, params: EnvParams, num_games: int
) -> tuple[tuple[Observation, GlobalState], tuple[Observation, GlobalState]]:
    """Per team (home, away), its observation and global state as views of `block`."""
    _, teams = block_layout(params, num_games)
    home, away = (
        tuple({key: block[where].reshape(shape) for key, where, shape in part} for part in team)
        for team in teams
    )
    return (home[0], home[1]), (away[0], away[1])


def view_arrays(obs: Observation, glob: GlobalState) -> tuple[np.ndarray, ...]:
    """A team's observation and global-state arrays as the kernels take them: one tuple,
    `OBS_KEYS` then `GLOBAL_KEYS`."""
    return (*map(obs.__getitem__, OBS_KEYS), *map(glob.__getitem__, GLOBAL_KEYS))


def observe(
    state: EnvState,
    params: EnvParams,
    team: int,
    out: tuple[Observation | None, GlobalState | None] | None = None,
) -> tuple[Observation, GlobalState]:
    """`team`'s observations `[B, N_team, ...]` and global state `[B, ...]` of `state`.

    With `out` (from `empty_observation` / `empty_global_state`, or C-contiguous views of a
    rollout buffer of the same shapes), the arrays are written in place and returned; a
    `None` in `out` is allocated.
    """
    obs, glob = (None, None) if out is None else out
    if obs is None:
        obs = empty_observation(params, team, state.num_games)
    if glob is None:
        glob = empty_global_state(params, team, state.num_games)
    observe_kernels.observe_kernel(
        state.arrays(),
        kernels.kernel_params(params),
        team,
        view_arrays(obs, glob),
    )
    return obs, glob
