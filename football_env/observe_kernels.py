"""Compiled observation kernels: every player's egocentric view and each critic's global
state for a whole batch, and a step followed by both teams' observations in one call.

They take what the physics kernels take (`football_env.kernels`): the state's arrays as one
tuple and a `KernelParams`; a team's output arrays come as one tuple too
(`football_env.observation.view_arrays`), or both teams' as one flat block
(`football_env.observation.block_layout`), which is cheaper to pass. Positions and speeds
are divided by the units the params name (`KernelParams.len_scale` ...): football_env's for
the paper's physics, the bridge's (`rcss_bridge.contract.frames.Scales`) for the server's.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from football_env import server_kernels
from football_env.kernels import named, step_kernel
from football_env.params import F_BALL, F_ENTITY, F_GLOBAL_BALL, F_GLOBAL_ENTITY, F_SELF


@njit(cache=True, error_model="numpy", fastmath=True)
def observe_kernel(state, params, team, views):
    """Write `team`'s egocentric observations and its critic's global state into `views`
    (`OBS_KEYS` then `GLOBAL_KEYS` order: self, ball, teammates and mask, opponents and
    mask; ball, team, opponents).

    Egocentric vectors are world offsets rotated into the player's frame (x along its
    heading), so they need no canonicalisation; absolute quantities are rotated by pi for the
    away team so that every team attacks +x. An entity is visible iff its ego x > 0 (a 180°
    cone); invisible entities have all-zero features and mask 0. The entity loop is branch
    free and writes through flat views, which keeps it at a few nanoseconds per entity.
    """
    pos, heading, vel, last_action, start_pos, ball_pos, ball_vel = state[:7]
    t = state[8]
    o_self, o_ball, o_mates, m_mates, o_opps, m_opps, g_ball, g_team, g_opps = views
    kp = named(params)
    n_home = kp.n_home
    n_players = pos.shape[1]
    own0 = 0 if team == 0 else n_home
    own_n = n_home if team == 0 else n_players - n_home
    opp0 = n_home if team == 0 else 0
    opp_n = n_players - own_n
    s = 1.0 if team == 0 else -1.0
    inv_len, inv_wid = 1.0 / kp.len_scale, 1.0 / kp.wid_scale
    inv_ball, inv_player = 1.0 / kp.ball_scale, 1.0 / kp.player_scale
    f_ent = o_opps.shape[3]
    flat_mates, flat_m_mates = o_mates.reshape(-1), m_mates.reshape(-1)
    flat_opps, flat_m_opps = o_opps.reshape(-1), m_opps.reshape(-1)
    # World-frame features of every player of the current game: x, y, cos, sin, vx, vy.
    w = np.empty((n_players, 6))
    for b in range(pos.shape[0]):
        for p in range(n_players):
            w[p, 0], w[p, 1] = pos[b, p, 0], pos[b, p, 1]
            w[p, 2], w[p, 3] = math.cos(heading[b, p]), math.sin(heading[b, p])
            w[p, 4], w[p, 5] = vel[b, p, 0], vel[b, p, 1]
        bx, by = ball_pos[b, 0], ball_pos[b, 1]
        bvx, bvy = ball_vel[b, 0], ball_vel[b, 1]
        remaining = (kp.episode - t[b]) / kp.episode
        g_ball[b, 0] = s * bx * inv_len
        g_ball[b, 1] = s * by * inv_wid
        g_ball[b, 2] = s * bvx * inv_ball
        g_ball[b, 3] = s * bvy * inv_ball
        g_ball[b, 4] = remaining
        for k in range(n_players):
            p = own0 + k if k < own_n else opp0 + k - own_n
            g = g_team[b, k] if k < own_n else g_opps[b, k - own_n]
            g[0] = s * w[p, 0] * inv_len
            g[1] = s * w[p, 1] * inv_wid
            g[2] = s * w[p, 2]
            g[3] = s * w[p, 3]
            g[4] = s * w[p, 4] * inv_player
            g[5] = s * w[p, 5] * inv_player
            g[6] = s * start_pos[b, p, 0] * inv_len
            g[7] = s * start_pos[b, p, 1] * inv_wid
            g[8] = last_action[b, p, 0]
            g[9] = last_action[b, p, 1]
        for i in range(own_n):
            p = own0 + i
            x, y, c, sn = w[p, 0], w[p, 1], w[p, 2], w[p, 3]
            me = o_self[b, i]
            me[0] = s * x * inv_len
            me[1] = s * y * inv_wid
            me[2] = s * c
            me[3] = s * sn
            me[4] = last_action[b, p, 0]
            me[5] = last_action[b, p, 1]
            me[6] = s * start_pos[b, p, 0] * inv_len
            me[7] = s * start_pos[b, p, 1] * inv_wid
            me[8] = remaining
            dx, dy = bx - x, by - y
            ex = dx * c + dy * sn
            vis = 1.0 if ex > 0.0 else 0.0
            ob = o_ball[b, i]
            ob[0] = vis
            ob[1] = vis * ex * inv_len
            ob[2] = vis * (dy * c - dx * sn) * inv_len
            ob[3] = vis * (bvx * c + bvy * sn) * inv_ball
            ob[4] = vis * (bvy * c - bvx * sn) * inv_ball
            row = (b * own_n + i) * (own_n - 1)
            for k in range(own_n - 1):
                q = own0 + (k if k < i else k + 1)
                _entity(flat_mates, flat_m_mates, row + k, f_ent, w, last_action, b, q,
                        x, y, c, sn, inv_len, inv_player)  # fmt: skip
            row = (b * own_n + i) * opp_n
            for k in range(opp_n):
                _entity(flat_opps, flat_m_opps, row + k, f_ent, w, last_action, b, opp0 + k,
                        x, y, c, sn, inv_len, inv_player)  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _entity(out, mask, slot, f_ent, w, last_action, b, q, x, y, c, sn, inv_len, inv_player):
    """Player q (world features w[q]) as entity `slot` of a view from x, y facing (c, sn)."""
    dx, dy = w[q, 0] - x, w[q, 1] - y
    ex = dx * c + dy * sn
    vis = 1.0 if ex > 0.0 else 0.0
    o = slot * f_ent
    mask[slot] = vis
    out[o] = vis * ex * inv_len
    out[o + 1] = vis * (dy * c - dx * sn) * inv_len
    out[o + 2] = vis * (w[q, 2] * c + w[q, 3] * sn)
    out[o + 3] = vis * (w[q, 3] * c - w[q, 2] * sn)
    out[o + 4] = vis * (w[q, 4] * c + w[q, 5] * sn) * inv_player
    out[o + 5] = vis * (w[q, 5] * c - w[q, 4] * sn) * inv_player
    out[o + 6] = vis * last_action[b, q, 0]
    out[o + 7] = vis * last_action[b, q, 1]


@njit(cache=True, inline="always", error_model="numpy")
def _step_and_observe(state, formation, params, actions, auto_reset, out, home_views, away_views):
    """The physics' step kernel, then both teams' `observe_kernel` unless the step refused a
    non-finite action; its return value. One exit (`server_kernels`' module docstring: an
    early return leaves reference counting in the compiled code)."""
    rewards, goals, done, final_score = out
    if named(params).rcss:
        code = server_kernels.step_kernel(state, formation, params, actions, auto_reset,
                                          rewards, goals, done, final_score)  # fmt: skip
    else:
        code = step_kernel(state, formation, params, actions, auto_reset, rewards, goals, done,
                           final_score)  # fmt: skip
    if code < 0:
        observe_kernel(state, params, 0, home_views)
        observe_kernel(state, params, 1, away_views)
    return code


@njit(cache=True, error_model="numpy")
def step_observe_kernel(state, formation, params, actions, auto_reset, out, home_views, away_views):
    """`step_kernel`, then both teams' `observe_kernel`, in one call (one dispatch); `out` is
    (rewards, goals, done, final_score)."""
    return _step_and_observe(state, formation, params, actions, auto_reset, out, home_views,
                             away_views)  # fmt: skip


@njit(cache=True, error_model="numpy")
def step_observe_block_kernel(state, formation, params, actions, auto_reset, out, block):
    """`step_observe_kernel` writing both teams' observations and global states into one flat
    float32 `block` laid out as `football_env.observation.block_layout` says.

    Made for one game, where passing the arrays is much of the step: each costs about 0.1 us
    per compiled call, so one block instead of eighteen views; the body is
    `step_observe_kernel`'s, inlined (a call to that kernel made a 1v1 step's compiled part
    half as long again).
    """
    n_games, n_players = state[0].shape[0], state[0].shape[1]
    n_home = named(params).n_home
    home, at = _team_block(block, 0, n_games, n_home, n_players - n_home)
    away, at = _team_block(block, at, n_games, n_players - n_home, n_home)
    if at != block.size:
        raise ValueError("the observation block's size does not match the game")
    return _step_and_observe(state, formation, params, actions, auto_reset, out, home, away)


@njit(cache=True, inline="always")
def _team_block(block, at, n_games, own, opp):
    """One team's observation and global-state arrays, views of `block` from offset `at` in
    `OBS_KEYS` then `GLOBAL_KEYS` order, and the offset after them."""
    o_self, at = _take(block, at, (n_games, own, F_SELF))
    o_ball, at = _take(block, at, (n_games, own, F_BALL))
    o_mates, at = _take(block, at, (n_games, own, own - 1, F_ENTITY))
    m_mates, at = _take(block, at, (n_games, own, own - 1))
    o_opps, at = _take(block, at, (n_games, own, opp, F_ENTITY))
    m_opps, at = _take(block, at, (n_games, own, opp))
    g_ball, at = _take(block, at, (n_games, F_GLOBAL_BALL))
    g_team, at = _take(block, at, (n_games, own, F_GLOBAL_ENTITY))
    g_opps, at = _take(block, at, (n_games, opp, F_GLOBAL_ENTITY))
    return (o_self, o_ball, o_mates, m_mates, o_opps, m_opps, g_ball, g_team, g_opps), at


@njit(cache=True, inline="always")
def _take(block, at, shape):
    """The next `shape` of `block` from offset `at`, and the offset after it."""
    size = 1
    for n in shape:
        size *= n
    return block[at : at + size].reshape(shape), at + size
