"""The step kernel of `physics="rcss"`: rcssserver 19's cycle for a whole batch of games.

The rules and numbers are in `football_env.server_model` (its table, phase by phase); the
kernel takes what `football_env.kernels.step_kernel` takes and fills the same outputs, so
`football_env.core` runs either. Everything happens in football_env's frame (y up, angles
counter-clockwise): a server turn of +M degrees (clockwise on the monitor) lowers the
heading, as a positive `rotate` does in the paper's physics. The phases of a game's cycle:

    _simple_commands -> _apply_commands -> _move_objects -> _collisions -> _referee
    -> _recover -> _shaping, rewards, (kick-off after a goal), the clock

`command_step_kernel` takes the server commands themselves (`rcss_bridge.gap` replays a
live server's commands with it).

`vel` holds the server's velocity (what moves the object next cycle, already decayed), so a
player's last displacement is vel / player_decay, as the bridge reads the trainer's state.

Speed: numba counts references to the arrays each phase takes out of `state`, and the
compiler removes the counts it can pair up; each one left in the loop over games is an atomic
add per game (about 70 were left once, more than half of the kernel's time). It pairs them
when no array is last used in a branch, after a loop's `break` or an early `return`: hence
the phases' single exits, and `_advance` a function of its own (`end_step` uses `state` last
in a branch).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from football_env.kernels import (
    _first_non_finite,
    _towards,
    _uniform,
    _wrap,
    end_step,
    named,
)

EPS = 1.0e-10  # rcssserver's EPS
NONE, DASH, TURN, KICK = 0.0, 1.0, 2.0, 3.0  # command kinds, `cmd[..., 0]`


@njit(cache=True, inline="always", error_model="numpy")
def _polar(key, c, radius):
    """A vector of length U(0, radius) in a uniform direction (the server's noise): (x, y)."""
    r = _uniform(key, c, 0.0, radius)
    a = _uniform(key, c + np.uint64(1), -math.pi, math.pi)
    return r * math.cos(a), r * math.sin(a)


@njit(cache=True, inline="always", error_model="numpy")
def _simple_commands(b, state, kp, actions, cmd):
    """Game b's `[move, rotate]` actions as the bridge's `simple` mode sends them
    (`rcss_bridge.contract.actions.simple_command`) into `cmd [B, P, 3]`: a turn when the owed
    rotation reaches a full step (or the player stands still), else a kick of `kick_power`
    when the ball is kickable (ahead, or at the goal's centre with `kick_aim="goal"`), else
    a dash of |move| · max_dash_power forwards or backwards, else nothing."""
    pos, vel, ball_pos, owed = state[0], state[2], state[5], state[12]
    bx, by = ball_pos[b, 0], ball_pos[b, 1]
    for p in range(pos.shape[1]):
        move = min(max(actions[b, p, 0], -1.0), 1.0)
        o = owed[b, p] + kp.turn_step * min(max(actions[b, p, 1], -1.0), 1.0)
        dx, dy = bx - pos[b, p, 0], by - pos[b, p, 1]
        kind, value, direction = NONE, 0.0, 0.0
        if abs(o) >= kp.turn_step or (move == 0.0 and o != 0.0):
            inertia = 1.0 + kp.inertia * math.sqrt(vel[b, p, 0] ** 2 + vel[b, p, 1] ** 2)
            kind, value = TURN, min(max(o * inertia, -kp.max_moment), kp.max_moment)
            left = o - value / inertia
            o = 0.0 if abs(left) < 1e-9 else left
        elif dx * dx + dy * dy <= kp.kickable * kp.kickable:
            kind, value = KICK, kp.kick_power
            if kp.kick_at_goal:  # at the centre of the goal the player's team attacks
                goal_x = kp.half_length if p < kp.n_home else -kp.half_length
                to_goal = math.atan2(-pos[b, p, 1], goal_x - pos[b, p, 0])
                direction = math.degrees(_wrap(state[1][b, p] - to_goal))
        elif move != 0.0:
            kind, value, direction = DASH, abs(move) * kp.max_dash, 0.0 if move > 0.0 else 180.0
        owed[b, p] = o
        cmd[b, p, 0], cmd[b, p, 1], cmd[b, p, 2] = kind, value, direction


@njit(cache=True, inline="always", error_model="numpy")
def _dash_rate(direction, kp):
    """The server's power factor of a dash `direction` degrees off the body."""
    d, back, side = abs(direction), kp.back_dash_rate, kp.side_dash_rate
    if d > 90.0:
        return back - (back - side) * (1.0 - (d - 90.0) / 90.0)
    return side + (1.0 - side) * (1.0 - d / 90.0)


@njit(cache=True, inline="always", error_model="numpy")
def _apply_commands(b, state, kp, cmd, c, accel):
    """Every player's command `cmd[b]` (kind, power or moment, direction in server
    degrees: clockwise from the body) of game b, as the server takes them: turns turn the
    body now, kicks add to the ball's acceleration (returned), dashes fill `accel [P, 2]` and
    spend stamina. The last actions are the bridge's `equivalent_action` of each command.
    Returns (ball ax, ball ay, counter)."""
    pos, heading, vel, last_action = state[0], state[1], state[2], state[3]
    ball_pos, ball_vel, keys, stamina = state[5], state[6], state[9], state[11]
    key, noise = keys[b], kp.rcss_noise
    bx, by = ball_pos[b, 0], ball_pos[b, 1]
    bspeed = math.sqrt(ball_vel[b, 0] ** 2 + ball_vel[b, 1] ** 2)
    bax = bay = 0.0
    for p in range(pos.shape[1]):
        kind, value, direction = cmd[b, p, 0], cmd[b, p, 1], cmd[b, p, 2]
        h = heading[b, p]
        accel[p, 0] = accel[p, 1] = 0.0
        last_move = last_rotate = 0.0
        if kind == TURN:
            speed = math.sqrt(vel[b, p, 0] ** 2 + vel[b, p, 1] ** 2)
            turned = min(max(value, -kp.max_moment), kp.max_moment) / (1.0 + kp.inertia * speed)
            u = noise * _uniform(key, c, -kp.player_rand, kp.player_rand)
            c += np.uint64(1)
            heading[b, p] = _wrap(h - math.radians(turned * (1.0 + u)))
            last_rotate = min(max(turned / kp.turn_step, -1.0), 1.0)
        elif kind == KICK:
            dx, dy = bx - pos[b, p, 0], by - pos[b, p, 1]
            dist = math.sqrt(dx * dx + dy * dy)
            if dist <= kp.kickable:
                power = min(max(value, -kp.max_power), kp.max_power)
                dir_diff = abs(_wrap(math.atan2(dy, dx) - h)) / math.pi  # in [0, 1]
                edge = (dist - kp.player_size - kp.ball_size) / kp.kick_margin
                accel_r = power * kp.kick_rate * (1.0 - 0.25 * dir_diff - 0.25 * edge)
                angle = h - math.radians(min(max(direction, -kp.max_moment), kp.max_moment))
                pos_rate = 0.5 + 0.25 * (dir_diff + edge)
                speed_rate = 0.5 + 0.5 * bspeed / (kp.ball_speed * kp.ball_decay)
                spread = kp.kick_rand * power / kp.max_power * (pos_rate + speed_rate)
                nx, ny = _polar(key, c, noise * spread)
                c += np.uint64(2)
                bax += accel_r * math.cos(angle) + nx
                bay += accel_r * math.sin(angle) + ny
        elif kind == DASH:
            power = min(max(value, 0.0), kp.max_dash)
            d = min(max(direction, -180.0), 180.0)
            d = float(np.rint(d))  # dash_angle_step 1
            used = min(power, stamina[b, p, 0] + kp.extra_stamina)
            a = stamina[b, p, 1] * used * _dash_rate(d, kp) * kp.dash_rate
            angle = h - math.radians(d)
            accel[p, 0], accel[p, 1] = a * math.cos(angle), a * math.sin(angle)
            stamina[b, p, 0] = max(0.0, stamina[b, p, 0] - used)
            last_move = power / kp.max_dash * math.cos(math.radians(d))
        last_action[b, p, 0], last_action[b, p, 1] = last_move, last_rotate
    return bax, bay, c


@njit(cache=True, inline="always", error_model="numpy")
def _inc(x, y, vx, vy, ax, ay, max_accel, max_speed, rand, decay, key, c):
    """One object's move (the server's `MPObject::_inc`): (x, y, vx, vy)."""
    if ax != 0.0 or ay != 0.0:
        a = math.sqrt(ax * ax + ay * ay)
        if a > max_accel:
            ax, ay = ax * max_accel / a, ay * max_accel / a
        vx, vy = vx + ax, vy + ay
        s = math.sqrt(vx * vx + vy * vy)
        if s > max_speed:
            vx, vy = vx * max_speed / s, vy * max_speed / s
    nx, ny = _polar(key, c, rand * math.sqrt(vx * vx + vy * vy))
    vx, vy = vx + nx, vy + ny
    return x + vx, y + vy, vx * decay, vy * decay


@njit(cache=True, inline="always", error_model="numpy")
def _move_objects(b, state, kp, bax, bay, c, accel):
    """Every player, then the ball, moves one cycle; players stay within `pitch_margin` of
    the lines. Returns the counter."""
    pos, vel, ball_pos, ball_vel, keys = state[0], state[2], state[5], state[6], state[9]
    key, noise = keys[b], kp.rcss_noise
    lx, ly = kp.half_length + kp.pitch_margin, kp.half_width + kp.pitch_margin
    for p in range(pos.shape[1]):
        x, y, vx, vy = _inc(pos[b, p, 0], pos[b, p, 1], vel[b, p, 0], vel[b, p, 1],
                            accel[p, 0], accel[p, 1], kp.player_accel, kp.player_speed,
                            noise * kp.player_rand, kp.player_decay, key, c)  # fmt: skip
        c += np.uint64(2)
        pos[b, p, 0], pos[b, p, 1] = min(max(x, -lx), lx), min(max(y, -ly), ly)
        vel[b, p, 0], vel[b, p, 1] = vx, vy
    x, y, vx, vy = _inc(ball_pos[b, 0], ball_pos[b, 1], ball_vel[b, 0], ball_vel[b, 1], bax,
                        bay, kp.ball_accel, kp.ball_speed, noise * kp.ball_rand, kp.ball_decay,
                        key, c)  # fmt: skip
    ball_pos[b, 0], ball_pos[b, 1], ball_vel[b, 0], ball_vel[b, 1] = x, y, vx, vy
    return c + np.uint64(2)


@njit(cache=True, inline="always", error_model="numpy")
def _apart(ax, ay, bx, by, reach, key, c):
    """Where two overlapping objects go (the server's `calcCollisionPos`): pushed apart about
    their midpoint to `reach` (+ EPS), a random direction when they coincide.
    Returns (ax, ay, bx, by, counter)."""
    mx, my = (ax + bx) / 2.0, (ay + by) / 2.0
    dx, dy = ax - mx, ay - my
    d = math.sqrt(dx * dx + dy * dy)
    half = reach / 2.0 + EPS
    if d < EPS:
        angle = _uniform(key, c, -math.pi, math.pi)
        c += np.uint64(1)
        dx, dy = half * math.cos(angle), half * math.sin(angle)
    else:
        dx, dy = dx * half / d, dy * half / d
    for _ in range(10):
        if 4.0 * (dx * dx + dy * dy) >= reach * reach:
            break
        dx, dy = dx * 1.0001, dy * 1.0001
    return mx + dx, my + dy, mx - dx, my - dy, c


@njit(cache=True, inline="always", error_model="numpy")
def _add_pushes(moved, hits, i, ix, iy, j, jx, jy):
    """One overlapping pair's pushes into a round's sums: objects i and j to (ix, iy), (jx, jy)."""
    moved[i, 0] += ix
    moved[i, 1] += iy
    moved[j, 0] += jx
    moved[j, 1] += jy
    hits[i] += 1.0
    hits[j] += 1.0


@njit(cache=True, inline="always", error_model="numpy")
def _collisions(b, state, kp, c, moved, hits, hit):
    """Overlapping ball-player and player-player pairs of game b pushed apart, each object to
    the mean of its pushes, for up to 10 rounds; what collided has its velocity times
    `bounce`. `moved [P + 1, 2]`, `hits [P + 1]`, `hit [P + 1]` are scratch (the ball last).
    Returns the counter."""
    pos, ball_pos, key = state[0], state[5], state[9][b]
    n = pos.shape[1]
    ball_reach = kp.ball_size + kp.player_size
    player_reach = 2.0 * kp.player_size
    for k in range(n + 1):  # loops, not slice fills: numba's cost hundreds of ns here
        hit[k] = False
    rounds, overlap = 0, True  # a while loop: no `break` (module docstring, speed)
    while overlap and rounds < 10:
        rounds += 1
        overlap = False
        for k in range(n + 1):
            moved[k, 0], moved[k, 1], hits[k] = 0.0, 0.0, 0.0
        for p in range(n):
            dx, dy = ball_pos[b, 0] - pos[b, p, 0], ball_pos[b, 1] - pos[b, p, 1]
            if dx * dx + dy * dy < ball_reach * ball_reach:
                qx, qy, px, py, c = _apart(ball_pos[b, 0], ball_pos[b, 1], pos[b, p, 0],
                                           pos[b, p, 1], ball_reach, key, c)  # fmt: skip
                _add_pushes(moved, hits, n, qx, qy, p, px, py)
                overlap = True
        for i in range(n - 1):
            for j in range(i + 1, n):
                dx, dy = pos[b, i, 0] - pos[b, j, 0], pos[b, i, 1] - pos[b, j, 1]
                if dx * dx + dy * dy < player_reach * player_reach:
                    ix, iy, jx, jy, c = _apart(pos[b, i, 0], pos[b, i, 1], pos[b, j, 0],
                                               pos[b, j, 1], player_reach, key, c)  # fmt: skip
                    _add_pushes(moved, hits, i, ix, iy, j, jx, jy)
                    overlap = True
        for k in range(n + 1):  # no-op in a round without overlaps
            if hits[k] > 0.0:
                hit[k] = True
                if k == n:
                    ball_pos[b, 0], ball_pos[b, 1] = moved[k, 0] / hits[k], moved[k, 1] / hits[k]
                else:
                    pos[b, k, 0], pos[b, k, 1] = moved[k, 0] / hits[k], moved[k, 1] / hits[k]
    vel, ball_vel = state[2], state[6]
    for k in range(n + 1):  # the ball in the loop: no array last used in a branch
        if hit[k]:
            if k == n:
                ball_vel[b, 0] *= kp.bounce
                ball_vel[b, 1] *= kp.bounce
            else:
                vel[b, k, 0] *= kp.bounce
                vel[b, k, 1] *= kp.bounce
    return c


@njit(cache=True, inline="always", error_model="numpy")
def _referee(b, state, kp, x0, y0):
    """A goal, or a ball out of play put back in (the bridge's trainer while set pieces are
    skipped), after the ball moved from (x0, y0). Returns the scorer: 0 home, 1 away, -1."""
    ball_pos, ball_vel = state[5], state[6]
    x, y = ball_pos[b, 0], ball_pos[b, 1]
    vx, vy = ball_vel[b, 0], ball_vel[b, 1]
    line = kp.half_length + kp.ball_size
    scorer, out = -1, abs(y) > kp.half_width + kp.ball_size
    if abs(x) > line:
        out = True
        if abs(x0) <= line and x != x0:
            side = 1.0 if x > 0.0 else -1.0
            y_line = y0 + (y - y0) / (x - x0) * (side * line - x0)
            if abs(y_line) <= kp.half_goal + kp.post:
                scorer, out = (0 if x > 0.0 else 1), False
    if out:  # back 1 m inside the lines, the crossed components reflected, damped
        vx, vy = vx / kp.ball_decay, vy / kp.ball_decay  # its last move
        limit_x, limit_y = kp.half_length - kp.out_margin, kp.half_width - kp.out_margin
        if abs(x) > limit_x:
            vx, vy = -vx * kp.out_damping, vy * kp.out_damping
        if abs(y) > limit_y:
            vx, vy = vx * kp.out_damping, -vy * kp.out_damping
        x, y = min(max(x, -limit_x), limit_x), min(max(y, -limit_y), limit_y)
    # one exit, the ball written back even unchanged: no array last used in a branch
    ball_pos[b, 0], ball_pos[b, 1] = x, y
    ball_vel[b, 0], ball_vel[b, 1] = vx, vy
    return scorer


@njit(cache=True, inline="always", error_model="numpy")
def _recover(b, state, kp):
    """The server's `updateStamina` for every player of game b."""
    stamina = state[11]
    for p in range(stamina.shape[1]):
        s, effort, recovery = stamina[b, p, 0], stamina[b, p, 1], stamina[b, p, 2]
        if s <= kp.recover_dec_thr * kp.stamina_max and recovery > kp.recover_min:
            recovery = max(recovery - kp.recover_dec, kp.recover_min)
        if s <= kp.effort_dec_thr * kp.stamina_max and effort > kp.effort_min:
            effort = max(effort - kp.effort_dec, kp.effort_min)
        if s >= kp.effort_inc_thr * kp.stamina_max and effort < kp.effort_max:
            effort = min(effort + kp.effort_inc, kp.effort_max)
        s = min(s + recovery * kp.stamina_inc, kp.stamina_max)
        stamina[b, p, 0], stamina[b, p, 1], stamina[b, p, 2] = s, effort, recovery


@njit(cache=True, inline="always", error_model="numpy")
def _shaping(b, state, kp, rewards, before, bx0, by0):
    """The shaped terms as the bridge computes them (`rcss_bridge.contract.episode`): each
    player's displacement (vel / player_decay, in football_env's speed units) towards where
    the ball was, its team's ball displacement towards the goal it attacks from where the
    ball was. Writes `rewards [B, P]` with the player terms; returns (b_home, b_away)."""
    pos, vel, ball_vel = state[0], state[2], state[6]
    p_unit = kp.move / (kp.player_speed * kp.player_decay)
    b_unit = kp.max_ball / (kp.ball_speed * kp.ball_decay)
    for p in range(pos.shape[1]):
        a = _towards(vel[b, p, 0] * p_unit, vel[b, p, 1] * p_unit,
                     bx0 - before[p, 0], by0 - before[p, 1])  # fmt: skip
        rewards[b, p] = kp.player_weight * a if kp.shaping else 0.0
    bvx, bvy = ball_vel[b, 0] * b_unit, ball_vel[b, 1] * b_unit  # outside the branch
    b_home = b_away = 0.0
    if kp.shaping:
        hl = kp.half_length
        b_home, b_away = _towards(bvx, bvy, hl - bx0, -by0), _towards(bvx, bvy, -hl - bx0, -by0)
    return b_home, b_away


@njit(cache=True, error_model="numpy")
def _advance(state, formation, kp, cmd, auto_reset, rewards, goals, done, final_score):
    """Every game's cycle once the commands `cmd [B, P, 3]` are known (the module docstring's
    phases after `_simple_commands`). Not inlined: `end_step` uses `state` last in a branch
    (a kick-off), which costs nothing on a function's arguments but leaves the reference
    counts of an inlined copy in the loop (module docstring, speed)."""
    n = state[0].shape[1]
    accel, before = np.empty((n, 2)), np.empty((n, 2))  # dash accelerations, positions before
    moved, hits, hit = np.empty((n + 1, 2)), np.empty(n + 1), np.empty(n + 1, dtype=np.bool_)
    pos, ball_pos, counters = state[0], state[5], state[10]
    for b in range(pos.shape[0]):
        for p in range(n):  # a loop, not `before[:, :] = pos[b]` (4x slower here)
            before[p, 0], before[p, 1] = pos[b, p, 0], pos[b, p, 1]
        bx0, by0 = ball_pos[b, 0], ball_pos[b, 1]
        c = counters[b]
        bax, bay, c = _apply_commands(b, state, kp, cmd, c, accel)
        c = _move_objects(b, state, kp, bax, bay, c, accel)
        c = _collisions(b, state, kp, c, moved, hits, hit)
        counters[b] = c
        scorer = _referee(b, state, kp, bx0, by0)
        _recover(b, state, kp)
        b_home, b_away = _shaping(b, state, kp, rewards, before, bx0, by0)
        end_step(b, state, formation, kp, scorer, b_home, b_away, auto_reset, rewards, goals,
                 done, final_score)  # fmt: skip


@njit(cache=True, error_model="numpy")
def step_kernel(state, formation, params, actions, auto_reset, rewards, goals, done, final_score):
    """`football_env.kernels.step_kernel` with the server's cycle (module docstring): the
    same arguments (`actions [B, P, 2]`), outputs and return value. Every game's commands
    first, then every game's cycle (each game's draws and arrays are its own)."""
    bad = _first_non_finite(actions)
    if bad >= 0:
        return bad
    kp = named(params)
    cmd = np.empty((state[0].shape[0], state[0].shape[1], 3))
    for b in range(state[0].shape[0]):
        _simple_commands(b, state, kp, actions, cmd)
    _advance(state, formation, kp, cmd, auto_reset, rewards, goals, done, final_score)
    return -1


@njit(cache=True, error_model="numpy")
def command_step_kernel(
    state, formation, params, commands, auto_reset, rewards, goals, done, final_score
):
    """`step_kernel` with the players' server commands given: `commands [B, P, 3]` (kind
    `NONE`/`DASH`/`TURN`/`KICK`, power or moment, direction in server degrees), as a
    client sends them. Returns -1 or the flat index of the first non-finite value."""
    bad = _first_non_finite(commands)
    if bad >= 0:
        return bad
    _advance(state, formation, named(params), commands, auto_reset, rewards, goals, done,
             final_score)  # fmt: skip
    return -1
