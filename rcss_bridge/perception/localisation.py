"""Where a player is: absolute position and head direction from the flags it sees.

A landmark at `f` seen at distance d and direction a (degrees from the head, towards +y) means
`f = p + d * (cos, sin)(head + a)` for the player's position p and global head direction.
With two or more named landmarks `fit_pose` solves for p and head by weighted least squares
(a 2D Procrustes fit: rotation and shift that carry the landmarks' egocentric positions onto
their known ones), each weighted by 1/d², since the server's noise grows with distance
(distances quantised in log steps of 1%, directions to 1 degree). On other cycles (`see` comes
every second cycle at normal view width, or too few flags are in view) `Localiser` carries the
pose forward: the head turns by the neck change and the body turn the caller reports
(`turn_angle`), a seen line fixes the head, one seen flag fixes the position, and otherwise
the position moves by the sense_body velocity: rcssserver moves a player by its velocity and
then multiplies the velocity by `player_decay` before reporting it, so the last step was
`speed / player_decay` along `head + speed_dir` (`dead_reckon`), clipped to the area the server
keeps players in. A player that collided (with another player, the ball or a post: the
sense_body's `collision`) had that velocity multiplied by -0.1 after it moved
(`COLLISION_VELOCITY`), so the step is the reported velocity turned round and scaled back up;
the push out of the other body (at most half the overlap) is not modelled. In crowded 11v11
play this cut the 95th percentile of the position error from 0.70-0.73 m to 0.12-0.23 m
over seven games (`python -m rcss_bridge.measure --team-size 11 --players naive`). The
referee moving players away from a set piece is not modelled: the next fix corrects it.

Coordinates and angles are the server's (see `rcss_bridge.protocol.messages`); the body direction is
`head - neck` with the neck angle `SenseBody.head_angle`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rcss_bridge.protocol.landmarks import (
    HALF_LENGTH,
    HALF_WIDTH,
    LANDMARKS,
    PITCH_MARGIN,
    line_head_direction,
)
from rcss_bridge.protocol.messages import See, SenseBody

DEFAULT_PLAYER_DECAY = 0.4  # player_type 0 (homogeneous players)
DEFAULT_INERTIA_MOMENT = 5.0  # player_type 0
# rcssserver multiplies the velocity of an object that collided (with a player, the ball or a
# post) by this after moving it and pushing it out of the other (Stadium::collisions)
COLLISION_VELOCITY = -0.1
MIN_DISTANCE = 1.0  # weights 1/d² are capped for landmarks closer than this
# The server keeps players within the outer flags: |x| <= 57.5, |y| <= 39.
X_LIMIT = HALF_LENGTH + PITCH_MARGIN
Y_LIMIT = HALF_WIDTH + PITCH_MARGIN


def normalize_angle(degrees: float) -> float:
    """The same direction in [-180, 180).

    >>> normalize_angle(190.0), normalize_angle(-180.0)
    (-170.0, -180.0)
    """
    return (degrees + 180.0) % 360.0 - 180.0


def polar_offset(distance: float, direction: float) -> tuple[float, float]:
    """The server vector of something seen at `distance` in global direction `direction`."""
    radians = math.radians(direction)
    return distance * math.cos(radians), distance * math.sin(radians)


def fit_pose(
    *, landmarks: np.ndarray, distances: np.ndarray, directions: np.ndarray
) -> tuple[float, float, float]:
    """Position (x, y) and global head direction (degrees) that best explain the landmarks.

    landmarks   [N, 2] their true positions (N >= 2, not all at one point)
    distances   [N]    seen distances
    directions  [N]    seen directions, degrees relative to the head
    """
    radians = np.radians(directions)
    local = distances[:, None] * np.stack([np.cos(radians), np.sin(radians)], axis=1)  # [N, 2]
    weights = 1.0 / np.maximum(distances, MIN_DISTANCE) ** 2  # [N]
    weights = weights / weights.sum()
    local_mean = weights @ local  # [2]
    world_mean = weights @ landmarks  # [2]
    lc, wc = local - local_mean, landmarks - world_mean  # [N, 2] centred
    cross = weights @ (lc[:, 0] * wc[:, 1] - lc[:, 1] * wc[:, 0])
    dot = weights @ (lc[:, 0] * wc[:, 0] + lc[:, 1] * wc[:, 1])
    head = math.atan2(cross, dot)
    cos, sin = math.cos(head), math.sin(head)
    x = world_mean[0] - (cos * local_mean[0] - sin * local_mean[1])
    y = world_mean[1] - (sin * local_mean[0] + cos * local_mean[1])
    return float(x), float(y), normalize_angle(math.degrees(head))


def dead_reckon(
    *, x: float, y: float, head: float, speed: float, speed_dir: float, player_decay: float
) -> tuple[float, float]:
    """Position after the step that left the reported velocity (speed, speed_dir from the head),
    kept within the area the server keeps players in (`X_LIMIT`, `Y_LIMIT`).

    >>> dead_reckon(x=1.0, y=2.0, head=30.0, speed=0.2, speed_dir=-30.0, player_decay=0.4)
    (1.5, 2.0)
    >>> dead_reckon(x=57.0, y=0.0, head=0.0, speed=0.4, speed_dir=0.0, player_decay=0.4)
    (57.5, 0.0)
    """
    step = speed / player_decay
    angle = math.radians(head + speed_dir)
    new_x = min(max(x + step * math.cos(angle), -X_LIMIT), X_LIMIT)
    new_y = min(max(y + step * math.sin(angle), -Y_LIMIT), Y_LIMIT)
    return new_x, new_y


def turn_angle(*, moment: float, speed: float, inertia_moment: float) -> float:
    """How far `(turn moment)` turns the body (without the server's ±player_rand noise).

    The moment is clipped to [-180, 180] and divided by 1 + inertia_moment * speed, with speed
    the velocity reported in the sense_body before the turn.

    >>> turn_angle(moment=60.0, speed=0.2, inertia_moment=5.0)  # 60 / (1 + 5 * 0.2)
    30.0
    """
    return max(-180.0, min(180.0, moment)) / (1.0 + inertia_moment * speed)


@dataclass(frozen=True)
class Pose:
    """A player's estimated pose; `landmarks` says how many flags fixed it (0: reckoned)."""

    x: float
    y: float
    head: float  # global head direction, degrees
    neck: float  # head relative to the body (SenseBody.head_angle)
    landmarks: int

    @property
    def body(self) -> float:
        return normalize_angle(self.head - self.neck)


class Localiser:
    """One player's pose from its sense_body and see messages, cycle by cycle.

        localiser = Localiser(player_decay=0.4)
        localiser.reset(x=-10.0, y=5.0, body=0.0)     # optional: where the trainer put it
        pose = localiser.update(sense_body, see, turned=turn_angle(...))

    `update` returns None until the first fix when no pose was given.
    """

    def __init__(
        self, *, player_decay: float = DEFAULT_PLAYER_DECAY, min_landmarks: int = 2
    ) -> None:
        if min_landmarks < 2:
            raise ValueError("a fit needs at least 2 landmarks")
        self.player_decay = player_decay
        self.min_landmarks = min_landmarks
        self.pose: Pose | None = None

    def reset(self, *, x: float, y: float, body: float, neck: float = 0.0) -> None:
        self.pose = Pose(x, y, normalize_angle(body + neck), neck, landmarks=0)

    def update(
        self, body: SenseBody, see: See | None = None, *, turned: float = 0.0
    ) -> Pose | None:
        """The pose at this cycle; `turned` is the body turn (degrees) done since the last one."""
        neck = body.head_angle
        seen = [m for m in see.landmarks if m.name in LANDMARKS] if see is not None else []
        if len(seen) >= self.min_landmarks:
            x, y, fitted = fit_pose(
                landmarks=np.array([LANDMARKS[m.name] for m in seen if m.name is not None]),
                distances=np.array([m.distance for m in seen]),
                directions=np.array([m.direction for m in seen]),
            )
            self.pose = Pose(x, y, fitted, neck, landmarks=len(seen))
            return self.pose
        head = self._head(see, neck, turned)
        if head is None:
            return None
        if seen:
            fixes = [_from_landmark(m.name, m.distance, m.direction, head) for m in seen]
            x = sum(fix[0] for fix in fixes) / len(fixes)
            y = sum(fix[1] for fix in fixes) / len(fixes)
            self.pose = Pose(x, y, head, neck, landmarks=len(seen))
        elif self.pose is not None:
            speed, speed_dir = body.speed, body.speed_dir or 0.0
            if body.collisions:  # the server turned the velocity that moved it round
                speed, speed_dir = speed / -COLLISION_VELOCITY, speed_dir + 180.0
            x, y = dead_reckon(
                x=self.pose.x,
                y=self.pose.y,
                head=head,
                speed=speed,
                speed_dir=speed_dir,
                player_decay=self.player_decay,
            )
            self.pose = Pose(x, y, head, neck, landmarks=0)
        else:
            return None
        return self.pose

    def _head(self, see: See | None, neck: float, turned: float) -> float | None:
        """The head direction without a fit: from the nearest seen line, else carried on."""
        if see is not None and see.lines:
            line = min(see.lines, key=lambda seen_line: seen_line.distance)
            return line_head_direction(line.name, line.direction)
        if self.pose is not None:
            return normalize_angle(self.pose.head + turned + neck - self.pose.neck)
        return None


def _from_landmark(
    name: str | None, distance: float, direction: float, head: float
) -> tuple[float, float]:
    """The position that sees landmark `name` at (distance, direction) with this head."""
    fx, fy = LANDMARKS[name or ""]
    angle = math.radians(head + direction)
    return fx - distance * math.cos(angle), fy - distance * math.sin(angle)
