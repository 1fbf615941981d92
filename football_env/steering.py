"""Steering geometry for the handcrafted teams: pure functions, vectorised over any batch.

Everything here works on `[..., 2]` arrays in a team's canonical frame (it attacks +x) with
angles counter-clockwise, and takes keyword arguments; `football_env.teams` builds its bots
from these pieces. A player's own frame ("ego") has x along its heading and y to its left.

| functions                          | give                                                      |
|------------------------------------|-----------------------------------------------------------|
| `ego_to_world`, `world_to_ego`     | vectors turned between a player's frame and the pitch's   |
| `norm`, `dot`, `unit`              | lengths, dot products and unit vectors                    |
| `turn_towards`, `steer`            | `rotate` that faces a direction; `[move, rotate]` that    |
|                                    | runs to a point (optionally walking backwards)            |
| `predict_ball`, `segment_distance` | where a free ball rolls under friction; point-to-segment  |
|                                    | distance                                                  |
| `approach_point`, `kick_guard`     | where to run to push the ball one way (through it, or     |
|                                    | round it first); the move changed where the legs would    |
|                                    | kick the ball off its aim                                 |
| `defender_count`, `defender_spots` | how many defend, and their spots on a semicircle before   |
|                                    | the own goal                                              |
"""

from __future__ import annotations

import numpy as np

from football_env.params import EnvParams

MAX_ORBIT_ANGLE = 1.35  # rad: a circling player keeps the ball at most this far off its heading


def ego_to_world(*, ego: np.ndarray, cos: np.ndarray, sin: np.ndarray) -> np.ndarray:
    """World vectors [..., 2] of ego vectors [..., 2] seen with heading (cos, sin) [...]."""
    x, y = ego[..., 0], ego[..., 1]
    return np.stack([x * cos - y * sin, x * sin + y * cos], axis=-1)


def world_to_ego(*, vec: np.ndarray, cos: np.ndarray, sin: np.ndarray) -> np.ndarray:
    """Ego vectors [..., 2] (x along the heading, y to its left) of world vectors [..., 2]."""
    x, y = vec[..., 0], vec[..., 1]
    return np.stack([x * cos + y * sin, y * cos - x * sin], axis=-1)


def norm(vec: np.ndarray) -> np.ndarray:
    """Lengths [...] of vectors [..., 2]."""
    return np.asarray(np.sqrt(vec[..., 0] ** 2 + vec[..., 1] ** 2))


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products [...] of vectors [..., 2]."""
    return np.asarray(a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1])


def unit(vec: np.ndarray) -> np.ndarray:
    """`vec` [..., 2] scaled to length 1 ((1, 0) where it is zero)."""
    length = norm(vec)[..., None]
    return np.where(length > 1e-9, vec / np.maximum(length, 1e-9), np.array([1.0, 0.0]))


def turn_towards(*, ego_direction: np.ndarray, params: EnvParams) -> np.ndarray:
    """`rotate` [...] that turns towards `ego_direction` [..., 2], by at most one step's turn.

    Positive rotate turns clockwise, so a direction on the left (ego y > 0) gives rotate < 0.
    """
    angle = np.arctan2(ego_direction[..., 1], ego_direction[..., 0])
    return np.asarray(np.clip(-angle / params.turn_speed, -1.0, 1.0))


def steer(*, ego_target: np.ndarray, params: EnvParams, backwards: bool = False) -> np.ndarray:
    """`[move, rotate]` [..., 2] that turns towards and runs to the point at `ego_target`.

    The move follows the new heading, scaled by the cosine of the angle still left. With
    `backwards`, a target behind is reached walking backwards (the player keeps facing
    ahead) and the move shrinks within a step of the target, to stop on it.
    """
    back = backwards & (ego_target[..., 0] < 0.0)
    target = np.where(back[..., None], -ego_target, ego_target)
    rotate = turn_towards(ego_direction=target, params=params)
    move = np.cos(np.arctan2(target[..., 1], target[..., 0]) + params.turn_speed * rotate)
    if backwards:
        move = move * np.clip(norm(target) / params.move_speed, 0.0, 1.0)
    return np.stack([np.where(back, -move, move), rotate], axis=-1)


def predict_ball(
    *, ball: np.ndarray, ball_vel: np.ndarray, steps: np.ndarray, friction: float
) -> np.ndarray:
    """Where a free ball at `ball` [..., 2] with velocity `ball_vel` [..., 2] is after `steps`.

    Each step the ball moves by its velocity, which then shrinks by `friction`: after k steps
    it has gone `v (1 - friction^k) / (1 - friction)`. Walls and players are ignored.
    """
    return np.asarray(ball + ball_vel * ((1.0 - friction ** steps[..., None]) / (1.0 - friction)))


def segment_distance(*, start: np.ndarray, end: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Distance [...] from `point` to the segment from `start` to `end` (all [..., 2])."""
    seg = end - start
    length2 = np.maximum(dot(seg, seg), 1e-12)
    frac = np.clip(dot(point - start, seg) / length2, 0.0, 1.0)
    return np.asarray(norm(start + frac[..., None] * seg - point))


def approach_point(
    *,
    pos: np.ndarray,
    ball: np.ndarray,
    direction: np.ndarray,
    orbit_radius: float,
    lane: float,
    lead: float,
    clearance: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Where a player at `pos` [..., 2] should run to push `ball` [..., 2] along `direction`.

    `direction` [..., 2] is a unit vector. A player is *aligned* when it is behind the ball
    (less than 1 ahead of it along `direction`) and within `lane` of the line through the
    ball along `direction`; it runs at the point `lead` beyond the ball. Any other player
    runs to the spot `orbit_radius` behind the ball when the straight way there passes at
    least `clearance` from the ball (so that its legs stay off it), or else along the
    tangent to that circle that leads round to the back of the ball, with the ball in
    sight. Returns the target [..., 2] and `aligned` [...].
    """
    rel = pos - ball
    along = dot(rel, direction)
    side = rel[..., 1] * direction[..., 0] - rel[..., 0] * direction[..., 1]  # left of the line
    aligned = (along < 1.0) & (np.abs(side) < lane)
    spot = ball - orbit_radius * direction
    clear = segment_distance(start=pos, end=spot, point=ball) >= clearance
    dist = np.maximum(norm(rel), 1e-9)
    off = np.arcsin(np.minimum(orbit_radius / dist, np.sin(MAX_ORBIT_ANGLE)))
    # Left of the line the way round to the back is counter-clockwise about the ball, so the
    # player passes the ball on its right (heading clockwise of the ball); and vice versa.
    heading = np.arctan2(-rel[..., 1], -rel[..., 0]) - np.where(side >= 0.0, off, -off)
    reach = np.maximum(np.sqrt(np.maximum(dist**2 - orbit_radius**2, 0.0)), 2.0)
    tangent = pos + reach[..., None] * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
    target = np.where(clear[..., None], spot, tangent)
    return np.where(aligned[..., None], ball + lead * direction, target), aligned


def kick_guard(
    *,
    ego_ball: np.ndarray,
    actions: np.ndarray,
    ego_direction: np.ndarray,
    params: EnvParams,
    tolerance: float,
) -> np.ndarray:
    """`actions` [..., 2] with the move changed where it would kick the ball the wrong way.

    The legs kick when, after the move, the ball is within `radius` of the leg line and
    less than `leg_length + radius` along it; the kick goes along the new heading.
    `ego_ball` [..., 2] is the ball in the player's frame before the action, and
    `ego_direction` [..., 2] (unit) the way it should go. Where the new heading is more than
    `tolerance` off that way, a move that would kick becomes the nearest one that does not.
    """
    move, rotate = actions[..., 0], actions[..., 1]
    turn, speed, band = params.turn_speed * rotate, params.move_speed, params.radius
    c, s = np.cos(turn), -np.sin(turn)  # the heading turns clockwise by `turn`
    ahead = ego_ball[..., 0] * c + ego_ball[..., 1] * s  # the ball along the new heading
    aside = ego_ball[..., 1] * c - ego_ball[..., 0] * s
    wrong = ego_direction[..., 0] * c + ego_direction[..., 1] * s < np.cos(tolerance)
    # A move m leaves the ball `ahead - speed * m` in front of the leg line, so the
    # moves in [low, high] kick (widened a little against rounding).
    low = (ahead - band) / speed - 0.03
    high = (ahead + band) / speed + 0.03
    kicks = wrong & (move >= low) & (move <= high) & (np.abs(aside) < params.leg_length + band)
    take_low = (low >= -1.0) & ((high > 1.0) | (move - low <= high - move))
    fixed = np.clip(np.where(take_low, low, high), -1.0, 1.0)
    return np.stack([np.where(kicks, fixed, move), rotate], axis=-1)


def defender_count(team_size: int) -> int:
    """How many of a `teamwork` team's players defend: half, rounded down (11 -> 5, 2 -> 1)."""
    return team_size // 2


def defender_spots(
    *,
    bearing: np.ndarray,
    count: int,
    radius: float,
    keeper_radius: float,
    spacing: float,
    max_angle: float,
    half_length: float,
) -> np.ndarray:
    """Spots [..., count, 2] of `count` defenders before the own goal at (-half_length, 0).

    The defenders stand `spacing` apart on the semicircle of `radius` about the goal
    centre, in the y order of FORMATION_11's shirts, with the middle of the line at
    `bearing` [..., count] (radians from +x, as each defender reckons it; moved in so that
    the line ends within +-`max_angle`). With three or more, the first is a keeper
    `keeper_radius` out at that bearing.
    """
    keeper = int(count >= 3)
    offsets = (np.arange(count - keeper) - (count - keeper - 1) / 2) * (spacing / radius)
    limit = max(max_angle - (offsets[-1] if len(offsets) else 0.0), 0.0)
    angles = np.clip(bearing, -limit, limit) + np.concatenate([np.zeros(keeper), offsets])
    radii = np.array([keeper_radius] * keeper + [radius] * (count - keeper))
    return np.stack([radii * np.cos(angles) - half_length, radii * np.sin(angles)], axis=-1)
