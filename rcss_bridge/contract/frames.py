"""From the server's frame to football_env's: axes, angles, canonical team frames and units.

rcssserver: x from the left goal (-52.5) to the right one (+52.5), y down (towards the `b`
flags), angles in degrees, positive clockwise on the monitor (from +x towards +y).
football_env: y up, angles in radians, counter-clockwise; each team sees a canonical frame in
which it attacks +x. The left team (home) attacks the goal at x = +52.5, so its canonical frame
only flips y; the right team's frame is turned by pi as well:

| quantity            | left team (`side_sign` s = +1)  | right team (s = -1)             |
|---------------------|---------------------------------|---------------------------------|
| position, velocity  | (x, -y)                         | (-x, y)                         |
| heading (radians)   | -radians(direction)             | pi - radians(direction)         |

In general (x_c, y_c) = (s x, -s y) and (cos h_c, sin h_c) = (s cos d, -s sin d) for a server
direction d. Egocentric vectors need no team frame: x along the body, y to the player's left,
which in server coordinates is `ego_x = r . (cos d, sin d)`, `ego_y = r_x sin d - r_y cos d`.

`Scales` turns server units into football_env's feature ranges: positions by the half pitch
(52.5, 34; football_env divides by 50, 35 on its 100 x 70 pitch), ball velocities by
`ball_speed_max`, player velocities as last-cycle displacements (the reported velocity, already
decayed, over `player_decay`) by `player_speed_max`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from rcss_bridge.protocol.landmarks import HALF_LENGTH, HALF_WIDTH
from rcss_bridge.protocol.messages import ParamValue, Side


def side_sign(side: Side) -> float:
    """+1 for the left team (attacks +x already), -1 for the right team."""
    return 1.0 if side == "l" else -1.0


_FLIPS = {"l": np.array([1.0, -1.0]), "r": np.array([-1.0, 1.0])}  # (s, -s) per side


def canonical_xy(xy: np.ndarray, side: Side) -> np.ndarray:
    """Server positions or velocities `[..., 2]` in `side`'s canonical frame (y up).

    >>> canonical_xy(np.array([10.0, 5.0]), "r").tolist()
    [-10.0, 5.0]
    """
    return xy * _FLIPS[side]


def server_xy(xy: np.ndarray, side: Side) -> np.ndarray:
    """The inverse of `canonical_xy` (the same flip: it is its own inverse)."""
    return canonical_xy(xy, side)


def canonical_heading(direction: np.ndarray | float, side: Side) -> tuple[np.ndarray, np.ndarray]:
    """(cos, sin) of the canonical heading of server directions `direction` (degrees) [...]."""
    s = side_sign(side)
    radians = np.radians(direction)
    return s * np.cos(radians), -s * np.sin(radians)


def canonical_angle(direction: float, side: Side) -> float:
    """The canonical heading (radians, in [-pi, pi)) of one server direction (degrees).

    >>> canonical_angle(30.0, "l") == -math.pi / 6, canonical_angle(180.0, "r")
    (True, 0.0)
    """
    angle = -math.radians(direction) + (0.0 if side == "l" else math.pi)
    return (angle + math.pi) % (2 * math.pi) - math.pi


def server_direction(heading: float, side: Side) -> float:
    """The server direction (degrees, in [-180, 180)) of a canonical heading (radians).

    >>> server_direction(0.0, "r"), server_direction(math.pi / 2, "l")
    (180.0, -90.0)
    """
    degrees = -math.degrees(heading - (0.0 if side == "l" else math.pi))
    return (degrees + 180.0) % 360.0 - 180.0


def egocentric(rel: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Server vectors `rel [..., 2]` in the frame of a body facing `direction` (degrees) [...]:
    x ahead, y to the left, as football_env's egocentric features.

    >>> egocentric(np.array([0.0, 2.0]), np.array(0.0)).tolist()  # 2 m towards +y: to the right
    [0.0, -2.0]
    """
    radians = np.radians(direction)
    cos, sin = np.cos(radians), np.sin(radians)
    x, y = rel[..., 0], rel[..., 1]
    ahead = x * cos + y * sin
    out = np.empty((*ahead.shape, 2), dtype=ahead.dtype)  # np.stack's result, built in place
    out[..., 0] = ahead
    out[..., 1] = x * sin - y * cos
    return out


@dataclass(frozen=True)
class Scales:
    """Server units per unit of a normalised feature (see the module docstring)."""

    half_length: float = HALF_LENGTH
    half_width: float = HALF_WIDTH
    ball_speed_max: float = 3.0
    player_speed_max: float = 1.05
    player_decay: float = 0.4
    ball_decay: float = 0.94

    @classmethod
    def from_server(
        cls, server_param: Mapping[str, ParamValue], player_type: Mapping[str, ParamValue]
    ) -> Scales:
        """The scales of a server's `server_param` and the players' type (`player_type` 0
        for homogeneous players); the pitch size is fixed in rcssserver."""
        return cls(
            ball_speed_max=float(server_param.get("ball_speed_max", cls.ball_speed_max)),
            ball_decay=float(server_param.get("ball_decay", cls.ball_decay)),
            player_speed_max=float(player_type.get("player_speed_max", cls.player_speed_max)),
            player_decay=float(player_type.get("player_decay", cls.player_decay)),
        )

    @functools.cached_property
    def _half_pitch(self) -> np.ndarray:
        return np.array([self.half_length, self.half_width])

    def position(self, xy: np.ndarray) -> np.ndarray:
        """Absolute canonical positions `[..., 2]`, normalised: x / 52.5, y / 34."""
        return xy / self._half_pitch

    def player_displacement(self, velocity: np.ndarray) -> np.ndarray:
        """Reported (decayed) player velocities `[..., 2]` as last-cycle displacements over
        `player_speed_max`."""
        return velocity / (self.player_decay * self.player_speed_max)

    def ball_velocity(self, velocity: np.ndarray) -> np.ndarray:
        return velocity / self.ball_speed_max
