"""The batched core: `reset` and `step` for B games at once.

    params = EnvParams.for_team_size(11)
    state = reset(params, num_games=256, seed=0)
    for _ in range(1000):
        actions = rng.uniform(-1, 1, (256, params.num_players, 2))   # home then away
        state, out = step(state, actions, params)
        home_obs, home_global = observe(state, params, HOME)

`step` runs the compiled kernel over all games; finished episodes restart inside it (auto
reset), so the state and observations after a `done` belong to the next episode and
`out.final_score` holds the score the finished one ended with.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from football_env import kernels, observe_kernels, server_kernels
from football_env.kernels import kernel_params
from football_env.observation import GlobalState, Observation, view_arrays
from football_env.params import FORMATION_11, TEAM_NAMES, EnvParams
from football_env.state import EnvState, fresh_stamina, game_keys


@dataclass(frozen=True)
class StepOutput:
    """What one step produced, per game."""

    rewards: np.ndarray  # [B, P] float32, home players then away players
    goals: np.ndarray  # [B, 2] int64, goals scored this step by (home, away)
    done: np.ndarray  # [B] bool, the episode ended with this step
    final_score: np.ndarray  # [B, 2] int64, the score after this step (before any reset)

    @property
    def outcome(self) -> np.ndarray:
        """[B, 2] float: 1 win, 0.5 draw, 0 loss from `final_score` (meaningful where done)."""
        return outcome(self.final_score)


def outcome(score: np.ndarray) -> np.ndarray:
    """Game outcome per team from scores [..., 2]: win 1, draw 0.5, loss 0."""
    diff = np.sign(score[..., 0] - score[..., 1]).astype(np.float64)
    home = 0.5 + 0.5 * diff
    return np.stack([home, 1.0 - home], axis=-1)


def reset(params: EnvParams, num_games: int, seed: int = 0, first_game: int = 0) -> EnvState:
    """Fresh episodes for `num_games` games; game k draws from stream (seed, first_game + k)."""
    if num_games < 1:
        raise ValueError(f"num_games must be >= 1, got {num_games}")
    b, p = num_games, params.num_players
    state = EnvState(
        pos=np.zeros((b, p, 2)),
        heading=np.zeros((b, p)),
        vel=np.zeros((b, p, 2)),
        last_action=np.zeros((b, p, 2)),
        start_pos=np.zeros((b, p, 2)),
        ball_pos=np.zeros((b, 2)),
        ball_vel=np.zeros((b, 2)),
        score=np.zeros((b, 2), dtype=np.int64),
        t=np.zeros(b, dtype=np.int64),
        rng_key=game_keys(seed, b, first_game),
        rng_counter=np.zeros(b, dtype=np.uint64),
        stamina=fresh_stamina(b, p),
        owed_turn=np.zeros((b, p)),
    )
    kernels.reset_kernel(state.arrays(), FORMATION_11, kernel_params(params))
    return state


def check_actions(actions: np.ndarray, shape: tuple[int, ...], what: str = "actions") -> np.ndarray:
    """`actions` as a C-contiguous float64 array of `shape`; raise a clear error otherwise.

    Values are clipped to [-1, 1] and checked for NaN/inf inside the kernels.
    """
    arr = np.ascontiguousarray(actions, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(
            f"{what} must have shape {shape} ([..., 2] = [move, rotate]), got {arr.shape}"
        )
    return arr


def non_finite_error(flat_index: int, shape: tuple[int, ...], what: str = "actions") -> ValueError:
    """The error for a NaN/inf action that a kernel found at `flat_index` of `shape`."""
    where = [int(i) for i in np.unravel_index(flat_index, shape)]
    return ValueError(f"{what} contain NaN or inf (first at index {where}); nothing was stepped")


def team_non_finite_error(flat_index: int, num_games: int, params: EnvParams) -> ValueError:
    """`non_finite_error` for [B, P, 2] actions, naming the team and its own player index."""
    game, player, component = np.unravel_index(flat_index, (num_games, params.num_players, 2))
    team = 0 if player < params.team_sizes[0] else 1
    local = int(player) - team * params.team_sizes[0]
    shape = (num_games, params.team_sizes[team], 2)
    index = int(np.ravel_multi_index((game, local, component), shape))
    return non_finite_error(index, shape, f"{TEAM_NAMES[team]} actions")


def step(
    state: EnvState,
    actions: np.ndarray,
    params: EnvParams,
    *,
    auto_reset: bool = True,
    inplace: bool = False,
) -> tuple[EnvState, StepOutput]:
    """Advance every game of `state` by one step.

    `actions` [B, P, 2] holds `[move, rotate]` in [-1, 1] for home players then away players
    (values outside are clipped; NaN or a wrong shape raises and changes nothing). Returns the
    next state (`state` itself when `inplace`) and the step's rewards, goals and done flags.
    Deterministic given the state.
    """
    acts = check_actions(actions, (state.num_games, params.num_players, 2))
    return advance(state, acts, params, auto_reset=auto_reset, inplace=inplace)


def advance(
    state: EnvState,
    actions: np.ndarray,
    params: EnvParams,
    *,
    auto_reset: bool = True,
    inplace: bool = False,
    out: StepOutput | None = None,
) -> tuple[EnvState, StepOutput]:
    """`step` without the shape check: `actions` must be C-contiguous float64 [B, P, 2].

    `out` (from `empty_step_output`) is filled in place when given.
    """
    nxt = state if inplace else state.copy()
    if out is None:
        out = empty_step_output(state.num_games, params.num_players)
    kernel = server_kernels.step_kernel if params.physics == "rcss" else kernels.step_kernel
    code = kernel(
        nxt.arrays(),
        FORMATION_11,
        kernel_params(params),
        actions,
        auto_reset,
        *_output_args(out),
    )
    if code >= 0:
        raise non_finite_error(code, actions.shape)
    return nxt, out


def advance_and_observe(
    state: EnvState,
    actions: np.ndarray,
    params: EnvParams,
    *,
    views: tuple[tuple[Observation, GlobalState], tuple[Observation, GlobalState]],
    auto_reset: bool = True,
    out: StepOutput | None = None,
) -> tuple[int, StepOutput]:
    """`advance` in place, then both teams' observations into `views` ((obs, global) per team).

    One compiled call for all of it, which matters for small batches. Returns -1, or the flat
    index of the first non-finite action (then nothing was changed), and the step output.
    """
    if out is None:
        out = empty_step_output(state.num_games, params.num_players)
    (h_obs, h_glob), (a_obs, a_glob) = views
    code = observe_kernels.step_observe_kernel(
        state.arrays(),
        FORMATION_11,
        kernel_params(params),
        actions,
        auto_reset,
        _output_args(out),
        view_arrays(h_obs, h_glob),
        view_arrays(a_obs, a_glob),
    )
    return code, out


def advance_and_observe_block(
    state: EnvState,
    actions: np.ndarray,
    params: EnvParams,
    block: np.ndarray,
    *,
    auto_reset: bool = True,
    out: StepOutput | None = None,
) -> tuple[int, StepOutput]:
    """`advance_and_observe` writing both teams' observations and global states into one flat
    float32 `block` of `observation.block_layout`'s size (see `observation.block_views`).

    One array to pass instead of eighteen views, most of the call's cost for one game.
    """
    if out is None:
        out = empty_step_output(state.num_games, params.num_players)
    code = observe_kernels.step_observe_block_kernel(
        state.arrays(),
        FORMATION_11,
        kernel_params(params),
        actions,
        auto_reset,
        _output_args(out),
        block,
    )
    return code, out


def empty_step_output(num_games: int, num_players: int) -> StepOutput:
    return StepOutput(
        rewards=np.empty((num_games, num_players), dtype=np.float32),
        goals=np.empty((num_games, 2), dtype=np.int64),
        done=np.empty(num_games, dtype=np.bool_),
        final_score=np.empty((num_games, 2), dtype=np.int64),
    )


def _output_args(out: StepOutput) -> tuple[np.ndarray, ...]:
    return out.rewards, out.goals, out.done, out.final_score
