"""Compiled kernels: physics, kick-offs and observations for a whole batch in one call each.

The loops over games and players live here, in numba, and nowhere else. The Python side
(`football_env.core`) allocates outputs, validates input and packs the params into the flat
`pv` vector indexed by the `P_*` constants below. Kernels are cached on disk after the first
compile.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from football_env.params import (
    BALL_SPEED_SCALE,
    LENGTH_SCALE,
    PLAYER_SPEED_SCALE,
    WIDTH_SCALE,
    EnvParams,
)

# Indices into the packed params vector.
(
    P_HALF_LENGTH,
    P_HALF_WIDTH,
    P_HALF_GOAL,
    P_RADIUS,
    P_LEG,
    P_PUSH,
    P_KICK,
    P_MAX_BALL,
    P_FRICTION,
    P_STOP,
    P_DAMPING,
    P_MOVE,
    P_TURN,
    P_NOISE,
    P_SPAWN_RANDOM,
    P_BALL_RANDOM,
    P_BALL_MARGIN,
    P_SHAPING,
    P_GOAL_R,
    P_BALL_W,
    P_PLAYER_W,
    P_EPISODE,
    P_N_HOME,
    P_N_AWAY,
    P_SIZE,
) = range(25)

TWO_PI = 2.0 * math.pi
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_INV_2_53 = 1.0 / 9007199254740992.0


@functools.lru_cache(maxsize=64)
def packed_params(params: EnvParams) -> np.ndarray:
    """The params as the flat float64 vector the kernels read (cached, read-only)."""
    pv = np.zeros(P_SIZE, dtype=np.float64)
    pv[P_HALF_LENGTH] = params.half_length
    pv[P_HALF_WIDTH] = params.half_width
    pv[P_HALF_GOAL] = params.goal_width / 2
    pv[P_RADIUS] = params.radius
    pv[P_LEG] = params.leg_length
    pv[P_PUSH] = params.body_push
    pv[P_KICK] = params.kick_speed
    pv[P_MAX_BALL] = params.max_ball_speed
    pv[P_FRICTION] = params.friction
    pv[P_STOP] = params.stop_speed
    pv[P_DAMPING] = params.wall_damping
    pv[P_MOVE] = params.move_speed
    pv[P_TURN] = params.turn_speed
    pv[P_NOISE] = params.spawn_noise
    pv[P_SPAWN_RANDOM] = params.spawn == "random"
    pv[P_BALL_RANDOM] = params.ball_spawn == "random"
    pv[P_BALL_MARGIN] = params.ball_spawn_margin
    pv[P_SHAPING] = params.shaping
    pv[P_GOAL_R] = params.goal_reward
    pv[P_BALL_W] = params.ball_reward_weight
    pv[P_PLAYER_W] = params.player_reward_weight
    pv[P_EPISODE] = params.episode_length
    pv[P_N_HOME], pv[P_N_AWAY] = params.team_sizes
    pv.flags.writeable = False
    return pv


@njit(cache=True, inline="always", error_model="numpy")
def _mix(z: np.uint64) -> np.uint64:
    """splitmix64 finaliser: a bijective hash of 64-bit words."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True, inline="always", error_model="numpy")
def _uniform(key: np.uint64, counter: np.uint64, low: float, high: float) -> float:
    """The counter-th uniform draw in [low, high) of the stream `key`."""
    z = _mix(key + (counter + np.uint64(1)) * _GOLDEN)
    return low + (high - low) * (float(z >> _S11) * _INV_2_53)


@njit(cache=True, error_model="numpy")
def game_keys_kernel(seed: np.uint64, num_games: int) -> np.ndarray:
    keys = np.empty(num_games, dtype=np.uint64)
    base = _mix(seed ^ np.uint64(0x5EED5EED5EED5EED))
    for b in range(num_games):
        keys[b] = _mix(base + np.uint64(b) * _GOLDEN)
    return keys


@njit(cache=True, inline="always", error_model="numpy")
def _wrap(angle: float) -> float:
    """Angle in [-pi, pi)."""
    if -math.pi <= angle < math.pi:
        return angle
    return angle - TWO_PI * math.floor((angle + math.pi) / TWO_PI)


@njit(cache=True, error_model="numpy")
def kickoff(b, full, pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, score, t,
            rng_key, rng_counter, formation, pv):  # fmt: skip
    """Put game b's players at fresh kick-off spots and the ball in play.

    `full` also restarts the episode (score and clock). Formation spawns (11 a side) add
    uniform noise of +-spawn_noise and clip to the own half; smaller teams and `spawn=random`
    draw each player uniformly in its own half. Headings are uniform. The away team is drawn
    the same way and rotated by pi about the centre spot.
    """
    hl, hw = pv[P_HALF_LENGTH], pv[P_HALF_WIDTH]
    key, c = rng_key[b], rng_counter[b]
    n_home = int(pv[P_N_HOME])
    for p in range(pos.shape[1]):
        team_n = n_home if p < n_home else pos.shape[1] - n_home
        slot = p if p < n_home else p - n_home
        if team_n == formation.shape[0] and pv[P_SPAWN_RANDOM] == 0.0:
            noise = pv[P_NOISE]
            x = formation[slot, 0] + _uniform(key, c, -noise, noise)
            y = formation[slot, 1] + _uniform(key, c + np.uint64(1), -noise, noise)
            x = min(max(x, -hl), 0.0)
            y = min(max(y, -hw), hw)
        else:
            x = _uniform(key, c, -hl, 0.0)
            y = _uniform(key, c + np.uint64(1), -hw, hw)
        h = _uniform(key, c + np.uint64(2), -math.pi, math.pi)
        c += np.uint64(3)
        if p >= n_home:
            x, y, h = -x, -y, _wrap(h + math.pi)
        pos[b, p, 0] = x
        pos[b, p, 1] = y
        start_pos[b, p, 0] = x
        start_pos[b, p, 1] = y
        heading[b, p] = h
        vel[b, p, 0] = 0.0
        vel[b, p, 1] = 0.0
        last_action[b, p, 0] = 0.0
        last_action[b, p, 1] = 0.0
    if pv[P_BALL_RANDOM] != 0.0:
        m = pv[P_BALL_MARGIN]
        ball_pos[b, 0] = _uniform(key, c, -hl + m, hl - m)
        ball_pos[b, 1] = _uniform(key, c + np.uint64(1), -hw + m, hw - m)
        c += np.uint64(2)
    else:
        ball_pos[b, 0] = 0.0
        ball_pos[b, 1] = 0.0
    ball_vel[b, 0] = 0.0
    ball_vel[b, 1] = 0.0
    rng_counter[b] = c
    if full:
        score[b, 0] = 0
        score[b, 1] = 0
        t[b] = 0


@njit(cache=True, error_model="numpy")
def reset_kernel(pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, score, t,
                 rng_key, rng_counter, formation, pv):  # fmt: skip
    for b in range(pos.shape[0]):
        kickoff(b, True, pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, score,
                t, rng_key, rng_counter, formation, pv)  # fmt: skip


@njit(cache=True, error_model="numpy")
def step_kernel(pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, score, t,
                rng_key, rng_counter, formation, pv, actions, auto_reset,
                rewards, goals, done, final_score):  # fmt: skip
    """Advance every game one step, in DESIGN.md's order.

    Players rotate and move; the ball takes body pushes and leg kicks from all players, is
    capped, moves and slows; then the goal check and the wall bounces. Writes per-player
    rewards [B, P], goals scored this step [B, 2], done [B] and the score at the end of
    finished episodes [B, 2]. Goals restart play; finished episodes restart when `auto_reset`.
    Actions are clipped to [-1, 1]. Returns -1, or, without touching anything, the flat index
    of the first non-finite action.
    """
    flat = actions.reshape(-1)
    for k in range(flat.size):
        if not math.isfinite(flat[k]):
            return k
    hl, hw, half_goal = pv[P_HALF_LENGTH], pv[P_HALF_WIDTH], pv[P_HALF_GOAL]
    radius, leg, push, kick = pv[P_RADIUS], pv[P_LEG], pv[P_PUSH], pv[P_KICK]
    max_ball, friction, stop, damping = pv[P_MAX_BALL], pv[P_FRICTION], pv[P_STOP], pv[P_DAMPING]
    move, turn = pv[P_MOVE], pv[P_TURN]
    shaping = pv[P_SHAPING] != 0.0
    goal_r, ball_w, player_w = pv[P_GOAL_R], pv[P_BALL_W], pv[P_PLAYER_W]
    episode = int(pv[P_EPISODE])
    n_home = int(pv[P_N_HOME])
    n_players = pos.shape[1]
    for b in range(pos.shape[0]):
        bx, by = ball_pos[b, 0], ball_pos[b, 1]
        # Players rotate, then move along the new heading; the shaping term `a` is the
        # displacement projected on the direction to the ball at the start of the step.
        for p in range(n_players):
            m = min(max(actions[b, p, 0], -1.0), 1.0)
            r = min(max(actions[b, p, 1], -1.0), 1.0)
            h = _wrap(heading[b, p] - turn * r)
            x0, y0 = pos[b, p, 0], pos[b, p, 1]
            x = min(max(x0 + move * m * math.cos(h), -hl), hl)
            y = min(max(y0 + move * m * math.sin(h), -hw), hw)
            heading[b, p] = h
            pos[b, p, 0], pos[b, p, 1] = x, y
            vel[b, p, 0], vel[b, p, 1] = x - x0, y - y0
            last_action[b, p, 0], last_action[b, p, 1] = m, r
            dx, dy = bx - x0, by - y0
            dist = math.sqrt(dx * dx + dy * dy)
            a_term = ((x - x0) * dx + (y - y0) * dy) / dist if dist > 0.0 else 0.0
            rewards[b, p] = player_w * a_term if shaping else 0.0
        # Ball contacts of all players add up.
        bvx, bvy = ball_vel[b, 0], ball_vel[b, 1]
        for p in range(n_players):
            dx, dy = bx - pos[b, p, 0], by - pos[b, p, 1]
            dist = math.sqrt(dx * dx + dy * dy)
            if dist < 2.0 * radius:
                bvx += push * dx / (dist + 1e-4)
                bvy += push * dy / (dist + 1e-4)
            if dist < leg + radius:
                ch, sh = math.cos(heading[b, p]), math.sin(heading[b, p])
                if abs(dx * ch + dy * sh) <= radius:
                    bvx += kick * ch
                    bvy += kick * sh
        speed = math.sqrt(bvx * bvx + bvy * bvy)
        if speed > max_ball:
            bvx *= max_ball / speed
            bvy *= max_ball / speed
        # Shaping term `b`: the moving velocity projected on the direction to each goal.
        b_home = b_away = 0.0
        if shaping:
            gx, gy = hl - bx, -by
            gd = math.sqrt(gx * gx + gy * gy)
            b_home = (bvx * gx + bvy * gy) / gd if gd > 0.0 else 0.0
            gx = -hl - bx
            gd = math.sqrt(gx * gx + gy * gy)
            b_away = (bvx * gx + bvy * gy) / gd if gd > 0.0 else 0.0
        bx += bvx
        by += bvy
        bvx *= friction
        bvy *= friction
        if math.sqrt(bvx * bvx + bvy * bvy) < stop:
            bvx = bvy = 0.0
        scorer = -1
        if abs(by) <= half_goal and abs(bx) > hl:
            scorer = 0 if bx > hl else 1
        else:
            if abs(bx) > hl:
                bx = hl if bx > 0.0 else -hl
                bvx, bvy = -bvx * damping, bvy * damping
            if abs(by) > hw:
                by = hw if by > 0.0 else -hw
                bvx, bvy = bvx * damping, -bvy * damping
        ball_pos[b, 0], ball_pos[b, 1] = bx, by
        ball_vel[b, 0], ball_vel[b, 1] = bvx, bvy
        goals[b, 0] = 1 if scorer == 0 else 0
        goals[b, 1] = 1 if scorer == 1 else 0
        g_home = 0.0 if scorer < 0 else (goal_r if scorer == 0 else -goal_r)
        for p in range(n_players):
            if p < n_home:
                rewards[b, p] += g_home + ball_w * b_home
            else:
                rewards[b, p] += -g_home + ball_w * b_away
        if scorer >= 0:
            score[b, scorer] += 1
            kickoff(b, False, pos, heading, vel, last_action, start_pos, ball_pos, ball_vel,
                    score, t, rng_key, rng_counter, formation, pv)  # fmt: skip
        t[b] += 1
        done[b] = t[b] >= episode
        final_score[b, 0], final_score[b, 1] = score[b, 0], score[b, 1]
        if done[b] and auto_reset:
            kickoff(b, True, pos, heading, vel, last_action, start_pos, ball_pos, ball_vel,
                    score, t, rng_key, rng_counter, formation, pv)  # fmt: skip
    return -1


@njit(cache=True, error_model="numpy", fastmath=True)
def observe_kernel(pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, t, pv, team,
                   o_self, o_ball, o_mates, m_mates, o_opps, m_opps,
                   g_ball, g_team, g_opps):  # fmt: skip
    """Write `team`'s egocentric observations and its critic's global state.

    Egocentric vectors are world offsets rotated into the player's frame (x along its
    heading), so they need no canonicalisation; absolute quantities are rotated by pi for the
    away team so that every team attacks +x. An entity is visible iff its ego x > 0 (a 180°
    cone); invisible entities have all-zero features and mask 0. The entity loop is branch
    free and writes through flat views, which keeps it at a few nanoseconds per entity.
    """
    n_home = int(pv[P_N_HOME])
    n_players = pos.shape[1]
    own0 = 0 if team == 0 else n_home
    own_n = n_home if team == 0 else n_players - n_home
    opp0 = n_home if team == 0 else 0
    opp_n = n_players - own_n
    s = 1.0 if team == 0 else -1.0
    inv_len, inv_wid = 1.0 / LENGTH_SCALE, 1.0 / WIDTH_SCALE
    inv_ball, inv_player = 1.0 / BALL_SPEED_SCALE, 1.0 / PLAYER_SPEED_SCALE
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
        remaining = (pv[P_EPISODE] - t[b]) / pv[P_EPISODE]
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


@njit(cache=True, error_model="numpy")
def step_observe_kernel(pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, score,
                        t, rng_key, rng_counter, formation, pv, actions, auto_reset,
                        rewards, goals, done, final_score,
                        h_self, h_ball, h_mates, h_m_mates, h_opps, h_m_opps,
                        h_gb, h_gt, h_go,
                        a_self, a_ball, a_mates, a_m_mates, a_opps, a_m_opps,
                        a_gb, a_gt, a_go):  # fmt: skip
    """`step_kernel`, then both teams' `observe_kernel`, in one call (one dispatch)."""
    code = step_kernel(pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, score, t,
                       rng_key, rng_counter, formation, pv, actions, auto_reset,
                       rewards, goals, done, final_score)  # fmt: skip
    if code >= 0:
        return code
    observe_kernel(pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, t, pv, 0,
                   h_self, h_ball, h_mates, h_m_mates, h_opps, h_m_opps,
                   h_gb, h_gt, h_go)  # fmt: skip
    observe_kernel(pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, t, pv, 1,
                   a_self, a_ball, a_mates, a_m_mates, a_opps, a_m_opps,
                   a_gb, a_gt, a_go)  # fmt: skip
    return -1
