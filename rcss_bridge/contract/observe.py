"""football_env's observation contract built from what rcssserver tells the players and the
trainer: the same keys, shapes and canonical frames (`football_env.observation`), so a
football_env policy plays here.

| key              | shape         | from                                                     |
|------------------|---------------|----------------------------------------------------------|
| `self`           | `[9]`         | the player's own estimate (`Localiser`: seen flags, dead  |
|                  |               | reckoning between sees): x / 52.5, y / 34, cos/sin       |
|                  |               | heading, last move, last rotate, start x / 52.5,         |
|                  |               | start y / 34, time remaining                             |
| `ball`           | `[5]`         | visible, ego x / 52.5, ego y / 52.5, ego v / ball_speed_max |
| `teammates`      | `[N - 1, 8]`  | ego x, y / 52.5, cos/sin relative heading, ego            |
| `opponents`      | `[N_opp, 8]`  | displacement / player_speed_max, last move, last rotate    |
| `*_mask`         | `[...]`       | 1 where visible, else 0 (features 0 too)                 |

Two ways to see (config `vision`):

- `see` (default): what the player's last `see` showed (at most a view period old: 1, 2 or 3
  cycles for narrow, normal, wide), turned into pitch positions with the pose at that see and
  expressed in the player's frame now. With `view_width="wide"` the server's view cone is
  180°, football_env's cone. Visible = seen and ego x > 0; players further than
  `unum_far_length` (20-40 m) come without a shirt number and fill their team's free slots,
  nearest first, with unknown last action. The ball moves on freely since its see. Velocities
  come from the see's distance and direction changes plus the player's own velocity (zero
  when the server gives no changes); relative headings from the seen body direction (0, 0
  when not given). Last actions of visible players are the env's own record.
- `cone`: football_env's rule on the trainer's true state: every entity with ego x > 0 seen
  from the player's true pose, exactly (an oracle view for parity checks); `self` is still the
  player's estimate.

The critic's global state (`global_state`) is the trainer's `see_global`: `ball [5]` x / 52.5,
y / 34, v / ball_speed_max, time remaining; `team [N, 10]`, `opponents [N_opp, 10]` x / 52.5,
y / 34, cos/sin heading, displacement / player_speed_max, start x / 52.5, start y / 34, last
move, last rotate; all in the team's canonical frame (`rcss_bridge.contract.frames`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np

from football_env.observation import (
    BALL,
    G_BALL,
    G_OPPONENTS,
    G_TEAM,
    OBS_DTYPE,
    OPPONENTS,
    OPPONENTS_MASK,
    SELF,
    TEAMMATES,
    TEAMMATES_MASK,
    GlobalState,
    Observation,
)
from football_env.params import F_BALL, F_ENTITY, F_GLOBAL_ENTITY, F_SELF
from rcss_bridge.contract.frames import Scales, canonical_heading, canonical_xy, egocentric
from rcss_bridge.perception.see import PlayerKey, SeenObject, SeenWorld, ball_after
from rcss_bridge.protocol.messages import SeeGlobal, Side

Vision: TypeAlias = Literal["see", "cone"]
VISIONS: tuple[Vision, ...] = ("see", "cone")


@dataclass(frozen=True)
class Truth:
    """The trainer's true state in server coordinates, players in the env's order."""

    pos: np.ndarray  # [P, 2]
    body: np.ndarray  # [P] degrees
    vel: np.ndarray  # [P, 2] as reported (already decayed)
    ball_pos: np.ndarray  # [2]
    ball_vel: np.ndarray  # [2]


def truth_from_view(view: SeeGlobal, order: Sequence[PlayerKey]) -> Truth:
    """`view`'s players in `order` (missing ones raise `KeyError`)."""
    by_key = {(p.team, p.unum): p for p in view.players}
    players = [by_key[key] for key in order]
    ball = view.ball
    return Truth(
        pos=np.array([(p.x, p.y) for p in players], dtype=np.float64).reshape(-1, 2),
        body=np.array([p.body for p in players], dtype=np.float64),
        vel=np.array([(p.vx, p.vy) for p in players], dtype=np.float64).reshape(-1, 2),
        ball_pos=np.array([ball.x, ball.y] if ball else [0.0, 0.0]),
        ball_vel=np.array([ball.vx, ball.vy] if ball else [0.0, 0.0]),
    )


def self_features(
    *,
    pos: np.ndarray,
    body: np.ndarray,
    last_action: np.ndarray,
    start: np.ndarray,
    remaining: float,
    side: Side,
    scales: Scales,
) -> np.ndarray:
    """`self [N, 9]` of one team from server-frame poses `pos [N, 2]`, `body [N]` (degrees),
    `last_action [N, 2]`, `start [N, 2]` (server frame) and the time remaining fraction."""
    out = np.empty((len(pos), F_SELF), dtype=OBS_DTYPE)
    out[:, 0:2] = scales.position(canonical_xy(pos, side))
    out[:, 2], out[:, 3] = canonical_heading(body, side)
    out[:, 4:6] = last_action
    out[:, 6:8] = scales.position(canonical_xy(start, side))
    out[:, 8] = remaining
    return out


def entity_features(
    *,
    origin: np.ndarray,
    body: np.ndarray,
    pos: np.ndarray,
    heading: np.ndarray,
    vel: np.ndarray,
    action: np.ndarray,
    known: np.ndarray,
    scales: Scales,
) -> tuple[np.ndarray, np.ndarray]:
    """Entity features `[N, M, 8]` and mask `[N, M]` seen by N players at `origin [N, 2]`
    facing `body [N]` (degrees), of M entities each: `pos [N, M, 2]`, `heading [N, M]`
    (degrees; NaN unknown), `vel [N, M, 2]` (reported player velocity; NaN unknown),
    `action [N, M, 2]`; `known [N, M]` says which the player has any view of."""
    facing = body[:, None]  # [N, 1]
    ego = egocentric(pos - origin[:, None, :], facing)  # [N, M, 2]
    mask = known & (ego[..., 0] > 0.0)
    out = np.zeros((*mask.shape, F_ENTITY), dtype=OBS_DTYPE)
    relative = np.radians(heading - facing)  # [N, M]
    has_heading = ~np.isnan(relative)
    moving = egocentric(_zero_nan(scales.player_displacement(vel)), facing)
    out[..., 0:2] = ego / scales.half_length
    out[..., 2] = np.where(has_heading, np.cos(relative), 0.0)
    out[..., 3] = np.where(has_heading, -np.sin(relative), 0.0)  # y up: the sign flips
    out[..., 4:6] = moving
    out[..., 6:8] = action
    out[~mask] = 0.0
    return out, mask.astype(OBS_DTYPE)


def ball_features(
    *,
    origin: np.ndarray,
    body: np.ndarray,
    pos: np.ndarray,
    vel: np.ndarray,
    known: np.ndarray,
    scales: Scales,
) -> np.ndarray:
    """`ball [N, 5]` seen by N players at `origin [N, 2]` facing `body [N]`: ball `pos [N, 2]`,
    `vel [N, 2]` (NaN unknown) as each player knows it, `known [N]`."""
    ego = egocentric(pos - origin, body)  # [N, 2]
    visible = known & (ego[:, 0] > 0.0)
    out = np.zeros((len(origin), F_BALL), dtype=OBS_DTYPE)
    out[:, 0] = 1.0
    out[:, 1:3] = ego / scales.half_length
    out[:, 3:5] = egocentric(_zero_nan(scales.ball_velocity(vel)), body)
    out[~visible] = 0.0
    return out


def global_state(
    *,
    truth: Truth,
    own: np.ndarray,
    opp: np.ndarray,
    start: np.ndarray,
    last_action: np.ndarray,
    remaining: float,
    side: Side,
    scales: Scales,
) -> GlobalState:
    """The critic's state of the team of players `own [N]` against `opp [N_opp]` (indices
    into the env's player order); `start [P, 2]` server frame, `last_action [P, 2]`."""
    ball = np.empty(5, dtype=OBS_DTYPE)
    ball[0:2] = scales.position(canonical_xy(truth.ball_pos, side))
    ball[2:4] = scales.ball_velocity(canonical_xy(truth.ball_vel, side))
    ball[4] = remaining
    entities = np.empty((len(truth.pos), F_GLOBAL_ENTITY), dtype=OBS_DTYPE)  # [P, 10]
    entities[:, 0:2] = scales.position(canonical_xy(truth.pos, side))
    entities[:, 2], entities[:, 3] = canonical_heading(truth.body, side)
    entities[:, 4:6] = scales.player_displacement(canonical_xy(truth.vel, side))
    entities[:, 6:8] = scales.position(canonical_xy(start, side))
    entities[:, 8:10] = last_action
    return {G_BALL: ball, G_TEAM: entities[own], G_OPPONENTS: entities[opp]}


def _scatter(target: np.ndarray, at: list[tuple[int, int]], values: object) -> None:
    """`target[i, j] = value` for each (i, j) of `at` (and its value), in one assignment."""
    if at:
        target[tuple(np.array(at).T)] = values


def _zero_nan(values: np.ndarray) -> np.ndarray:
    """`values` (a fresh array of finite numbers and NaN) with 0 for NaN, in place."""
    values[np.isnan(values)] = 0.0
    return values


def entity_order(own: np.ndarray, opp: np.ndarray) -> np.ndarray:
    """`[N, N - 1 + N_opp]` player indices each of `own`'s players sees, in the contract's
    order: teammates in shirt order without itself, then the opponents (read-only: one
    array per team layout)."""
    return _entity_order(tuple(own.tolist()), tuple(opp.tolist()))


@functools.lru_cache(maxsize=64)
def _entity_order(own: tuple[int, ...], opp: tuple[int, ...]) -> np.ndarray:
    rows = [[*own[:i], *own[i + 1 :], *opp] for i in range(len(own))]
    order = np.array(rows, dtype=np.int64).reshape(len(own), len(own) - 1 + len(opp))
    order.flags.writeable = False
    return order


def pack(
    self_: np.ndarray, ball: np.ndarray, entities: np.ndarray, mask: np.ndarray, n_mates: int
) -> Observation:
    """One team's observation dict from `self [N, 9]`, `ball [N, 5]` and the entity features
    `[N, M, 8]` and mask `[N, M]` in `entity_order`."""
    return {
        SELF: self_,
        BALL: ball,
        TEAMMATES: np.ascontiguousarray(entities[:, :n_mates]),
        TEAMMATES_MASK: np.ascontiguousarray(mask[:, :n_mates]),
        OPPONENTS: np.ascontiguousarray(entities[:, n_mates:]),
        OPPONENTS_MASK: np.ascontiguousarray(mask[:, n_mates:]),
    }


def cone_view(
    *, truth: Truth, own: np.ndarray, opp: np.ndarray, last_action: np.ndarray, scales: Scales
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`vision="cone"`: ball `[N, 5]`, entities `[N, M, 8]`, mask `[N, M]` of the team `own`
    from the true state, as football_env computes them."""
    order = entity_order(own, opp)  # [N, M]
    origin, body = truth.pos[own], truth.body[own]
    n = len(own)
    ball = ball_features(
        origin=origin,
        body=body,
        pos=np.broadcast_to(truth.ball_pos, (n, 2)),
        vel=np.broadcast_to(truth.ball_vel, (n, 2)),
        known=np.ones(n, dtype=bool),
        scales=scales,
    )
    entities, mask = entity_features(
        origin=origin,
        body=body,
        pos=truth.pos[order],
        heading=truth.body[order],
        vel=truth.vel[order],
        action=last_action[order],
        known=np.ones(order.shape, dtype=bool),
        scales=scales,
    )
    return ball, entities, mask


def see_view(
    *,
    worlds: Sequence[SeenWorld | None],
    now: int,
    origin: np.ndarray,
    body: np.ndarray,
    keys: Sequence[PlayerKey],
    own: np.ndarray,
    opp: np.ndarray,
    last_action: np.ndarray,
    scales: Scales,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`vision="see"`: ball `[N, 5]`, entities `[N, M, 8]`, mask `[N, M]` of the team `own`
    from each player's last see (`worlds [N]`, None: nothing recent) and its pose now
    (`origin [N, 2]`, `body [N]`) at cycle `now`; `keys [P]` names the env's players.

    A player seen without a shirt number takes a free slot of its team (the nearest such
    player the first free slot), with unknown last action (0, 0). The ball moves on freely
    from where it was seen (`ball_after`)."""
    order = entity_order(own, opp)  # [N, M]
    n, m = order.shape
    ball_pos, ball_vel = np.zeros((n, 2)), np.full((n, 2), np.nan)
    ball_known = np.zeros(n, dtype=bool)
    ages = np.zeros(n)
    pos, vel = np.zeros((n, m, 2)), np.full((n, m, 2), np.nan)
    heading = np.full((n, m), np.nan)
    known = np.zeros((n, m), dtype=bool)
    action = last_action[order].copy()  # [N, M, 2]
    seen_at: list[tuple[int, int]] = []  # (viewer, slot) of every player seen, and its view
    views: list[SeenObject] = []
    unknown_action: list[tuple[int, int]] = []
    for i, world in enumerate(worlds):
        if world is None:
            continue
        if world.ball is not None:
            ball_known[i] = True
            ball_pos[i] = world.ball.pos
            ages[i] = now - world.cycle
            if world.ball.vel is not None:
                ball_vel[i] = world.ball.vel
        free: dict[str, list[int]] = {}
        players = world.players
        for j, index in enumerate(order[i].tolist()):
            key = keys[index]
            seen = players.get(key)
            if seen is None:
                free.setdefault(key[0], []).append(j)
            else:
                seen_at.append((i, j))
                views.append(seen)
        here = origin[i].tolist()
        for team, unnamed in world.unnamed.items():
            near = sorted(unnamed, key=lambda o: math.dist(o.pos, here))
            for j, seen in zip(free.get(team, []), near, strict=False):
                seen_at.append((i, j))
                views.append(seen)
                unknown_action.append((i, j))
    # every seen player's slot filled at once
    _scatter(known, seen_at, True)
    _scatter(pos, seen_at, [seen.pos for seen in views])
    moving_seen = [
        (at, seen.vel) for at, seen in zip(seen_at, views, strict=True) if seen.vel is not None
    ]
    _scatter(vel, [at for at, _ in moving_seen], [v for _, v in moving_seen])
    facing_seen = [
        (at, seen.body) for at, seen in zip(seen_at, views, strict=True) if seen.body is not None
    ]
    _scatter(heading, [at for at, _ in facing_seen], [h for _, h in facing_seen])
    _scatter(action, unknown_action, 0.0)
    moving = ~np.isnan(ball_vel[:, 0])
    ball_pos[moving], ball_vel[moving] = ball_after(
        pos=ball_pos[moving], vel=ball_vel[moving], cycles=ages[moving], decay=scales.ball_decay
    )
    ball = ball_features(
        origin=origin, body=body, pos=ball_pos, vel=ball_vel, known=ball_known, scales=scales
    )
    entities, mask = entity_features(
        origin=origin,
        body=body,
        pos=pos,
        heading=heading,
        vel=vel,
        action=action,
        known=known,
        scales=scales,
    )
    return ball, entities, mask
