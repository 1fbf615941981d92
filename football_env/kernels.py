"""Compiled kernels: physics, kick-offs and observations for a whole batch in one call each.

The loops over games and players live here, in numba, and nowhere else. The Python side
(`football_env.core`) allocates outputs, validates input, and hands every kernel the same
two things: the state's arrays as one tuple (`EnvState.arrays()`, `STATE_FIELDS` order) and
the params as one record (`kernel_params`), which each kernel reads by name as a
`KernelParams` named tuple (`named`). A step is one compiled helper per phase, in the
paper's order (each helper's docstring states its rule), inlined into `step_kernel`:

    _move_players -> _ball_contacts -> _cap_speed -> _move_ball -> _goal_or_walls
    -> _add_team_rewards -> (kick-off after a goal) -> the clock

The observation kernels are in `football_env.observe_kernels`. Kernels are cached on disk
after the first compile.
"""

from __future__ import annotations

import functools
import math
import typing
from typing import NamedTuple

import numpy as np
from numba import njit

from football_env.params import (
    BALL_SPEED_SCALE,
    LENGTH_SCALE,
    PLAYER_SPEED_SCALE,
    WIDTH_SCALE,
    EnvParams,
)
from football_env.server_model import SERVER_MODEL, ServerModel

# The state arrays every kernel takes, as one tuple in this order (`EnvState`'s fields).
STATE_FIELDS = (
    "pos",
    "heading",
    "vel",
    "last_action",
    "start_pos",
    "ball_pos",
    "ball_vel",
    "score",
    "t",
    "rng_key",
    "rng_counter",
    "stamina",
    "owed_turn",
)


class KernelParams(NamedTuple):
    """`EnvParams` as the kernels read them: numbers only, by name (see `kernel_params`)."""

    half_length: float
    half_width: float
    half_goal: float
    radius: float
    leg: float
    push: float
    kick: float
    max_ball: float
    friction: float
    stop: float
    damping: float
    move: float
    turn: float
    noise: float
    spawn_random: bool
    ball_random: bool
    ball_margin: float
    shaping: bool
    goal_reward: float
    ball_weight: float
    player_weight: float
    episode: int
    n_home: int
    n_away: int
    # the observation's units (football_env.observation): positions, ball and player speeds
    len_scale: float
    wid_scale: float
    ball_scale: float
    player_scale: float
    # kick-off formation and its noise scaled onto the pitch (1 for the paper's physics)
    form_x: float
    form_y: float
    # physics "rcss": the server's model (football_env.server_model), its noise scaled
    rcss: bool
    rcss_noise: float
    player_size: float
    ball_size: float
    kickable: float
    kick_margin: float
    player_decay: float
    player_accel: float
    player_speed: float
    player_rand: float
    dash_rate: float
    max_dash: float
    back_dash_rate: float
    side_dash_rate: float
    inertia: float
    max_moment: float
    turn_step: float
    ball_decay: float
    ball_rand: float
    ball_speed: float
    ball_accel: float
    kick_rate: float
    max_power: float
    kick_rand: float
    kick_power: float
    kick_at_goal: bool
    stamina_max: float
    stamina_inc: float
    extra_stamina: float
    effort_max: float
    effort_min: float
    effort_dec_thr: float
    effort_dec: float
    effort_inc_thr: float
    effort_inc: float
    recover_dec_thr: float
    recover_dec: float
    recover_min: float
    bounce: float
    out_margin: float
    out_damping: float
    post: float
    pitch_margin: float


TWO_PI = 2.0 * math.pi
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_INV_2_53 = 1.0 / 9007199254740992.0


# A compiled kernel is handed the params as one record (a structured array of one element,
# `kernel_params`): typing an array argument costs a compiled call 0.4 us, a named tuple of
# these fields 2.4 us (a fifth of a one-game step). Inside, `named` turns it back into a
# `KernelParams`: plain values, which the compiler keeps in registers.
_NUMPY_TYPES = {float: np.float64, bool: np.bool_, int: np.int64}
KERNEL_PARAMS = np.dtype(
    [(name, _NUMPY_TYPES[kind]) for name, kind in typing.get_type_hints(KernelParams).items()]
)


@functools.lru_cache(maxsize=64)
def kernel_params(params: EnvParams, model: ServerModel = SERVER_MODEL) -> np.ndarray:
    """The params of `params` the kernels need, a read-only `KERNEL_PARAMS` record array of
    one element (cached: one per distinct `EnvParams` and server `model`, the constants of
    `physics="rcss"`)."""
    record = np.zeros(1, dtype=KERNEL_PARAMS)
    for name, value in zip(KernelParams._fields, _values(params, model), strict=True):
        record[name] = value
    record.flags.writeable = False
    return record


def _values(params: EnvParams, m: ServerModel) -> KernelParams:
    n_home, n_away = params.team_sizes
    rcss = params.physics == "rcss"
    return KernelParams(
        half_length=float(params.half_length),
        half_width=float(params.half_width),
        half_goal=float(params.goal_width) / 2,
        radius=float(params.radius),
        leg=float(params.leg_length),
        push=float(params.body_push),
        kick=float(params.kick_speed),
        max_ball=float(params.max_ball_speed),
        friction=float(params.friction),
        stop=float(params.stop_speed),
        damping=float(params.wall_damping),
        move=float(params.move_speed),
        turn=float(params.turn_speed),
        noise=float(params.spawn_noise),
        spawn_random=params.spawn == "random",
        ball_random=params.ball_spawn == "random",
        ball_margin=float(params.ball_spawn_margin),
        shaping=bool(params.shaping),
        goal_reward=float(params.goal_reward),
        ball_weight=float(params.ball_reward_weight),
        player_weight=float(params.player_reward_weight),
        episode=int(params.episode_length),
        n_home=int(n_home),
        n_away=int(n_away),
        len_scale=params.half_length if rcss else LENGTH_SCALE,
        wid_scale=params.half_width if rcss else WIDTH_SCALE,
        ball_scale=m.ball_speed_max if rcss else BALL_SPEED_SCALE,
        player_scale=m.player_speed_max * m.player_decay if rcss else PLAYER_SPEED_SCALE,
        form_x=params.half_length / LENGTH_SCALE if rcss else 1.0,
        form_y=params.half_width / WIDTH_SCALE if rcss else 1.0,
        rcss=rcss,
        rcss_noise=float(params.rcss_noise),
        player_size=m.player_size,
        ball_size=m.ball_size,
        kickable=m.kickable_area,
        kick_margin=m.kickable_margin,
        player_decay=m.player_decay,
        player_accel=m.player_accel_max,
        player_speed=m.player_speed_max,
        player_rand=m.player_rand,
        dash_rate=m.dash_power_rate,
        max_dash=m.max_dash_power,
        back_dash_rate=m.back_dash_rate,
        side_dash_rate=m.side_dash_rate,
        inertia=m.inertia_moment,
        max_moment=m.max_moment,
        turn_step=m.turn_step,
        ball_decay=m.ball_decay,
        ball_rand=m.ball_rand,
        ball_speed=m.ball_speed_max,
        ball_accel=m.ball_accel_max,
        kick_rate=m.kick_power_rate,
        max_power=m.max_power,
        kick_rand=m.kick_rand,
        kick_power=m.kick_power,
        kick_at_goal=params.kick_aim == "goal",
        stamina_max=m.stamina_max,
        stamina_inc=m.stamina_inc_max,
        extra_stamina=m.extra_stamina,
        effort_max=m.effort_max,
        effort_min=m.effort_min,
        effort_dec_thr=m.effort_dec_thr,
        effort_dec=m.effort_dec,
        effort_inc_thr=m.effort_inc_thr,
        effort_inc=m.effort_inc,
        recover_dec_thr=m.recover_dec_thr,
        recover_dec=m.recover_dec,
        recover_min=m.recover_min,
        bounce=m.collision_bounce,
        out_margin=m.ball_margin,
        out_damping=m.wall_damping,
        post=m.goal_post_radius,
        pitch_margin=m.pitch_margin,
    )


@njit(cache=True, inline="always", error_model="numpy")
def named(params):
    """The `KernelParams` of a `kernel_params` record array, inside a kernel."""
    p = params[0]
    return KernelParams(
        p.half_length, p.half_width, p.half_goal, p.radius, p.leg, p.push, p.kick,
        p.max_ball, p.friction, p.stop, p.damping, p.move, p.turn, p.noise,
        p.spawn_random, p.ball_random, p.ball_margin, p.shaping, p.goal_reward,
        p.ball_weight, p.player_weight, p.episode, p.n_home, p.n_away,
        p.len_scale, p.wid_scale, p.ball_scale, p.player_scale, p.form_x, p.form_y,
        p.rcss, p.rcss_noise, p.player_size, p.ball_size, p.kickable, p.kick_margin,
        p.player_decay, p.player_accel, p.player_speed, p.player_rand, p.dash_rate,
        p.max_dash, p.back_dash_rate, p.side_dash_rate, p.inertia, p.max_moment, p.turn_step,
        p.ball_decay, p.ball_rand, p.ball_speed, p.ball_accel, p.kick_rate, p.max_power,
        p.kick_rand, p.kick_power, p.kick_at_goal, p.stamina_max, p.stamina_inc,
        p.extra_stamina, p.effort_max, p.effort_min, p.effort_dec_thr, p.effort_dec,
        p.effort_inc_thr, p.effort_inc, p.recover_dec_thr, p.recover_dec, p.recover_min,
        p.bounce, p.out_margin, p.out_damping, p.post, p.pitch_margin,
    )  # fmt: skip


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
def kickoff(b, full, state, formation, kp):
    """Put game b's players at fresh kick-off spots and the ball in play.

    `full` also restarts the episode (score and clock). Formation spawns (11 a side) add
    uniform noise of +-spawn_noise and clip to the own half; smaller teams and `spawn=random`
    draw each player uniformly in its own half. Headings are uniform. The away team is drawn
    the same way and rotated by pi about the centre spot.
    """
    pos, heading, vel, last_action, start_pos, ball_pos, ball_vel, score, t = state[:9]
    keys, counters, stamina, owed = state[9:]
    hl, hw = kp.half_length, kp.half_width
    nx, ny = kp.noise * kp.form_x, kp.noise * kp.form_y
    key, c = keys[b], counters[b]
    for p in range(pos.shape[1]):
        team_n = kp.n_home if p < kp.n_home else pos.shape[1] - kp.n_home
        slot = p if p < kp.n_home else p - kp.n_home
        if team_n == formation.shape[0] and not kp.spawn_random:
            x = formation[slot, 0] * kp.form_x + _uniform(key, c, -nx, nx)
            y = formation[slot, 1] * kp.form_y + _uniform(key, c + np.uint64(1), -ny, ny)
            x = min(max(x, -hl), 0.0)
            y = min(max(y, -hw), hw)
        else:
            x = _uniform(key, c, -hl, 0.0)
            y = _uniform(key, c + np.uint64(1), -hw, hw)
        h = _uniform(key, c + np.uint64(2), -math.pi, math.pi)
        c += np.uint64(3)
        if p >= kp.n_home:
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
        stamina[b, p, 0] = kp.stamina_max
        stamina[b, p, 1] = kp.effort_max
        stamina[b, p, 2] = 1.0
        owed[b, p] = 0.0
    if kp.ball_random:
        m = kp.ball_margin
        ball_pos[b, 0] = _uniform(key, c, -hl + m, hl - m)
        ball_pos[b, 1] = _uniform(key, c + np.uint64(1), -hw + m, hw - m)
        c += np.uint64(2)
    else:
        ball_pos[b, 0] = 0.0
        ball_pos[b, 1] = 0.0
    ball_vel[b, 0] = 0.0
    ball_vel[b, 1] = 0.0
    counters[b] = c
    if full:
        score[b, 0] = 0
        score[b, 1] = 0
        t[b] = 0


@njit(cache=True, error_model="numpy")
def reset_kernel(state, formation, params):
    kp = named(params)
    for b in range(state[0].shape[0]):
        kickoff(b, True, state, formation, kp)


@njit(cache=True, inline="always", error_model="numpy")
def _first_non_finite(actions):
    """The flat index of the first NaN or inf action, or -1."""
    flat = actions.reshape(-1)
    for k in range(flat.size):
        if not math.isfinite(flat[k]):
            return k
    return -1


@njit(cache=True, inline="always", error_model="numpy")
def _move_players(b, state, kp, actions, rewards):
    """Every player of game b rotates, then moves along its new heading (clipped to the
    pitch); its shaping term `a` is the displacement projected on the direction to the ball
    at the start of the step (rewards[b, p] starts from it)."""
    pos, heading, vel, last_action = state[0], state[1], state[2], state[3]
    bx, by = state[5][b, 0], state[5][b, 1]
    hl, hw = kp.half_length, kp.half_width
    for p in range(pos.shape[1]):
        m = min(max(actions[b, p, 0], -1.0), 1.0)
        r = min(max(actions[b, p, 1], -1.0), 1.0)
        h = _wrap(heading[b, p] - kp.turn * r)
        x0, y0 = pos[b, p, 0], pos[b, p, 1]
        x = min(max(x0 + kp.move * m * math.cos(h), -hl), hl)
        y = min(max(y0 + kp.move * m * math.sin(h), -hw), hw)
        heading[b, p] = h
        pos[b, p, 0], pos[b, p, 1] = x, y
        vel[b, p, 0], vel[b, p, 1] = x - x0, y - y0
        last_action[b, p, 0], last_action[b, p, 1] = m, r
        dx, dy = bx - x0, by - y0
        dist = math.sqrt(dx * dx + dy * dy)
        a_term = ((x - x0) * dx + (y - y0) * dy) / dist if dist > 0.0 else 0.0
        rewards[b, p] = kp.player_weight * a_term if kp.shaping else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _ball_contacts(b, state, kp):
    """The ball velocity of game b after every player's body push and leg kick (they add
    up): (vx, vy)."""
    pos, heading = state[0], state[1]
    bx, by = state[5][b, 0], state[5][b, 1]
    bvx, bvy = state[6][b, 0], state[6][b, 1]
    for p in range(pos.shape[1]):
        dx, dy = bx - pos[b, p, 0], by - pos[b, p, 1]
        dist = math.sqrt(dx * dx + dy * dy)
        if dist < 2.0 * kp.radius:
            bvx += kp.push * dx / (dist + 1e-4)
            bvy += kp.push * dy / (dist + 1e-4)
        if dist < kp.leg + kp.radius:
            ch, sh = math.cos(heading[b, p]), math.sin(heading[b, p])
            if abs(dx * ch + dy * sh) <= kp.radius:
                bvx += kp.kick * ch
                bvy += kp.kick * sh
    return bvx, bvy


@njit(cache=True, inline="always", error_model="numpy")
def _cap_speed(bvx, bvy, kp):
    speed = math.sqrt(bvx * bvx + bvy * bvy)
    if speed > kp.max_ball:
        bvx *= kp.max_ball / speed
        bvy *= kp.max_ball / speed
    return bvx, bvy


@njit(cache=True, inline="always", error_model="numpy")
def _towards(vx, vy, dx, dy):
    """(vx, vy) projected on the direction (dx, dy); 0 for a zero direction."""
    d = math.sqrt(dx * dx + dy * dy)
    return (vx * dx + vy * dy) / d if d > 0.0 else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _move_ball(bx, by, bvx, bvy, kp):
    """The ball moves, then slows (and stops below `stop`): (x, y, vx, vy)."""
    bx += bvx
    by += bvy
    bvx *= kp.friction
    bvy *= kp.friction
    if math.sqrt(bvx * bvx + bvy * bvy) < kp.stop:
        bvx = bvy = 0.0
    return bx, by, bvx, bvy


@njit(cache=True, inline="always", error_model="numpy")
def _goal_or_walls(bx, by, bvx, bvy, kp):
    """The goal check, else the bounces off the end lines, then the sidelines (each clamps
    the ball to the line, reflects that component and damps both): (scorer, x, y, vx, vy),
    scorer 0 (home), 1 (away) or -1 (no goal)."""
    hl, hw = kp.half_length, kp.half_width
    if abs(by) <= kp.half_goal and abs(bx) > hl:
        return (0 if bx > hl else 1), bx, by, bvx, bvy
    if abs(bx) > hl:
        bx = hl if bx > 0.0 else -hl
        bvx, bvy = -bvx * kp.damping, bvy * kp.damping
    if abs(by) > hw:
        by = hw if by > 0.0 else -hw
        bvx, bvy = bvx * kp.damping, -bvy * kp.damping
    return -1, bx, by, bvx, bvy


@njit(cache=True, inline="always", error_model="numpy")
def _add_team_rewards(b, rewards, kp, scorer, b_home, b_away):
    """Each player's goal reward (+1 scored, -1 conceded) and its team's ball term `b`."""
    g_home = 0.0 if scorer < 0 else (kp.goal_reward if scorer == 0 else -kp.goal_reward)
    for p in range(rewards.shape[1]):
        if p < kp.n_home:
            rewards[b, p] += g_home + kp.ball_weight * b_home
        else:
            rewards[b, p] += -g_home + kp.ball_weight * b_away


@njit(cache=True, inline="always", error_model="numpy")
def end_step(b, state, formation, kp, scorer, b_home, b_away, auto_reset, rewards, goals, done,
             final_score):  # fmt: skip
    """The end of game b's step, once the ball has moved (both physics): the goal flags, the
    goal rewards and ball terms, the score (a goal restarts play), the clock, `done` and the
    final score (a finished episode restarts when `auto_reset`)."""
    score, t = state[7], state[8]
    goals[b, 0] = 1 if scorer == 0 else 0
    goals[b, 1] = 1 if scorer == 1 else 0
    _add_team_rewards(b, rewards, kp, scorer, b_home, b_away)
    if scorer >= 0:
        score[b, scorer] += 1
        kickoff(b, False, state, formation, kp)
    t[b] += 1
    done[b] = t[b] >= kp.episode
    final_score[b, 0], final_score[b, 1] = score[b, 0], score[b, 1]
    if done[b] and auto_reset:
        kickoff(b, True, state, formation, kp)


@njit(cache=True, error_model="numpy")
def step_kernel(state, formation, params, actions, auto_reset, rewards, goals, done, final_score):
    """Advance every game one step, phase by phase in the module docstring's order.

    Writes per-player rewards [B, P], goals scored this step [B, 2], done [B] and the score
    at the end of finished episodes [B, 2]. Goals restart play; finished episodes restart
    when `auto_reset`. Actions are clipped to [-1, 1]. Returns -1, or, without touching
    anything, the flat index of the first non-finite action.
    """
    bad = _first_non_finite(actions)
    if bad >= 0:
        return bad
    kp = named(params)
    ball_pos, ball_vel = state[5], state[6]
    hl = kp.half_length
    for b in range(ball_pos.shape[0]):
        _move_players(b, state, kp, actions, rewards)
        bvx, bvy = _ball_contacts(b, state, kp)
        bvx, bvy = _cap_speed(bvx, bvy, kp)
        bx, by = ball_pos[b, 0], ball_pos[b, 1]
        # shaping term `b`: the ball's velocity projected on the direction to each goal
        b_home = _towards(bvx, bvy, hl - bx, -by) if kp.shaping else 0.0
        b_away = _towards(bvx, bvy, -hl - bx, -by) if kp.shaping else 0.0
        bx, by, bvx, bvy = _move_ball(bx, by, bvx, bvy, kp)
        scorer, bx, by, bvx, bvy = _goal_or_walls(bx, by, bvx, bvy, kp)
        ball_pos[b, 0], ball_pos[b, 1] = bx, by
        ball_vel[b, 0], ball_vel[b, 1] = bvx, bvy
        end_step(b, state, formation, kp, scorer, b_home, b_away, auto_reset, rewards, goals,
                 done, final_score)  # fmt: skip
    return -1
