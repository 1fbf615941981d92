"""What one `see` tells a player about the pitch: the ball and the players it shows,
placed in server coordinates with the player's pose of that cycle (`seen_world`).

A seen object at (distance, direction from the head) lies at
`pose + distance * (cos, sin)(head + direction)`; its velocity is the relative velocity the
server's distance and direction changes give, plus the observer's own (`seen_object`).
Players seen without a shirt number (beyond `unum_far_length`) are kept by team
(`SeenWorld.unnamed`). A ball seen some cycles ago has moved on freely since (`ball_after`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TypeAlias

import numpy as np

from rcss_bridge.perception.localisation import Pose, polar_offset
from rcss_bridge.protocol.messages import See

PlayerKey: TypeAlias = tuple[str, int]  # (team name, uniform number)


@dataclass(frozen=True)
class SeenObject:
    """Something one see showed, in server coordinates; None where the see did not tell."""

    pos: tuple[float, float]
    vel: tuple[float, float] | None = None
    body: float | None = None  # global body direction, degrees


@dataclass(frozen=True)
class SeenWorld:
    """Everything one see showed, placed on the pitch with the pose of that cycle.

    `unnamed` holds, by team name, players seen without a shirt number (far away)."""

    cycle: int
    ball: SeenObject | None = None
    players: Mapping[PlayerKey, SeenObject] = field(default_factory=dict)
    unnamed: Mapping[str, tuple[SeenObject, ...]] = field(default_factory=dict)


def seen_object(
    *,
    pose: Pose,
    own_vel: tuple[float, float],
    distance: float,
    direction: float,
    dist_change: float | None,
    dir_change: float | None,
    body_dir: float | None = None,
) -> SeenObject:
    """An object seen at (distance, direction from the head) by a player at `pose` moving at
    `own_vel`. The server's changes are the relative velocity along and across the line of
    sight: v_rel = dist_change · e_r + radians(dir_change) · distance · e_t, with
    e_t = (-sin, cos) of the global direction; the object moves at v_rel + own_vel."""
    angle = pose.head + direction
    dx, dy = polar_offset(distance, angle)
    vel = None
    if dist_change is not None and dir_change is not None:
        radians = math.radians(angle)
        across = math.radians(dir_change) * distance
        vel = (
            dist_change * math.cos(radians) - across * math.sin(radians) + own_vel[0],
            dist_change * math.sin(radians) + across * math.cos(radians) + own_vel[1],
        )
    body = None if body_dir is None else pose.head + body_dir
    return SeenObject((pose.x + dx, pose.y + dy), vel, body)


def seen_world(*, see: See, pose: Pose, own_vel: tuple[float, float], cycle: int) -> SeenWorld:
    """`see` placed on the pitch; players without a team or shirt number are left out."""
    ball = None
    if see.ball is not None:
        ball = seen_object(
            pose=pose,
            own_vel=own_vel,
            distance=see.ball.distance,
            direction=see.ball.direction,
            dist_change=see.ball.dist_change,
            dir_change=see.ball.dir_change,
        )
    players: dict[PlayerKey, SeenObject] = {}
    unnamed: dict[str, list[SeenObject]] = {}
    for p in see.players:
        if p.team is None:
            continue
        seen = seen_object(
            pose=pose,
            own_vel=own_vel,
            distance=p.distance,
            direction=p.direction,
            dist_change=p.dist_change,
            dir_change=p.dir_change,
            body_dir=p.body_dir,
        )
        if p.unum is None:
            unnamed.setdefault(p.team, []).append(seen)
        else:
            players[(p.team, p.unum)] = seen
    return SeenWorld(cycle, ball, players, {k: tuple(v) for k, v in unnamed.items()})


def ball_after(
    *, pos: np.ndarray, vel: np.ndarray, cycles: np.ndarray, decay: float
) -> tuple[np.ndarray, np.ndarray]:
    """A free ball at `pos [..., 2]` moving `vel [..., 2]`, `cycles [...]` later: each cycle
    it moves by its velocity, which then decays.

    >>> [v.tolist() for v in ball_after(pos=np.zeros(2), vel=np.array([1.0, 0.0]),
    ...                                 cycles=np.array(2), decay=0.5)]  # 1 + 0.5
    [[1.5, 0.0], [0.25, 0.0]]
    """
    k = np.asarray(cycles, dtype=np.float64)[..., None]
    travelled = (1.0 - decay**k) / (1.0 - decay)
    return pos + vel * travelled, vel * decay**k
