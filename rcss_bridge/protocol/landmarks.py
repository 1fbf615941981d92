"""Where the flags, goals and lines of the rcssserver pitch are (the server's defaults).

Server coordinates: the pitch is 105 x 68, x from the left goal line (-52.5) to the right one
(+52.5), y from the top touch line (-34, the `t` flags) to the bottom one (+34, `b`). Names are
absolute for both teams: `g r` is always the goal at x = +52.5. A landmark seen at distance d
and direction a (degrees, from the head direction towards +y) lies at
`position + d * (cos, sin)(head + a)`.

| names                                   | where                                              |
|-----------------------------------------|----------------------------------------------------|
| `f c`, `f c t`, `f c b`                 | centre spot, ends of the halfway line              |
| `f l t`, `f l b`, `f r t`, `f r b`      | the four corners                                   |
| `g l`, `g r`, `f g l t` ... `f g r b`   | goal centres and posts (y = -/+ 7.01)              |
| `f p l t`, `f p l c`, ... `f p r b`     | penalty box corners, centre (x = -/+36, y = -/+20.16) |
| `f t 0`, `f t l 10` ... `f t r 50`      | 5 m outside the top touch line (y = -39), every 10 m |
| `f b 0`, `f b l 10` ... `f b r 50`      | 5 m outside the bottom touch line (y = +39)        |
| `f l 0`, `f l t 10` ... `f l b 30`      | 5 m behind the left goal line (x = -57.5), every 10 m |
| `f r 0`, `f r t 10` ... `f r b 30`      | 5 m behind the right goal line (x = +57.5)         |

`LANDMARKS` holds the 53 flags and 2 goals by name; `LINES` the four touch and goal lines.
A seen line `(l X) DIST DIR` gives the distance along the line of sight to where it meets the
line, and DIR = the angle between the two, in (-90, 90] (90 looking straight at it). From
inside the pitch the head's global direction is then `line_head_direction(name, DIR)`.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

PITCH_LENGTH = 105.0
PITCH_WIDTH = 68.0
GOAL_WIDTH = 14.02  # server_param goal_width; the goal posts sit at y = -/+ 7.01
PENALTY_AREA_LENGTH = 16.5
PENALTY_AREA_WIDTH = 40.32
PITCH_MARGIN = 5.0  # the outer flags stand this far outside the lines

HALF_LENGTH = PITCH_LENGTH / 2  # 52.5
HALF_WIDTH = PITCH_WIDTH / 2  # 34


def _build_landmarks() -> dict[str, tuple[float, float]]:
    x_end, y_side = HALF_LENGTH, HALF_WIDTH
    post = GOAL_WIDTH / 2
    x_box, y_box = HALF_LENGTH - PENALTY_AREA_LENGTH, PENALTY_AREA_WIDTH / 2
    x_out, y_out = HALF_LENGTH + PITCH_MARGIN, HALF_WIDTH + PITCH_MARGIN
    table: dict[str, tuple[float, float]] = {
        "f c": (0.0, 0.0),
        "f c t": (0.0, -y_side),
        "f c b": (0.0, y_side),
        "f l t": (-x_end, -y_side),
        "f l b": (-x_end, y_side),
        "f r t": (x_end, -y_side),
        "f r b": (x_end, y_side),
        "g l": (-x_end, 0.0),
        "g r": (x_end, 0.0),
        "f g l t": (-x_end, -post),
        "f g l b": (-x_end, post),
        "f g r t": (x_end, -post),
        "f g r b": (x_end, post),
        "f p l t": (-x_box, -y_box),
        "f p l c": (-x_box, 0.0),
        "f p l b": (-x_box, y_box),
        "f p r t": (x_box, -y_box),
        "f p r c": (x_box, 0.0),
        "f p r b": (x_box, y_box),
        "f t 0": (0.0, -y_out),
        "f b 0": (0.0, y_out),
        "f l 0": (-x_out, 0.0),
        "f r 0": (x_out, 0.0),
    }
    for step in (10, 20, 30, 40, 50):
        table[f"f t l {step}"] = (-float(step), -y_out)
        table[f"f t r {step}"] = (float(step), -y_out)
        table[f"f b l {step}"] = (-float(step), y_out)
        table[f"f b r {step}"] = (float(step), y_out)
    for step in (10, 20, 30):
        table[f"f l t {step}"] = (-x_out, -float(step))
        table[f"f l b {step}"] = (-x_out, float(step))
        table[f"f r t {step}"] = (x_out, -float(step))
        table[f"f r b {step}"] = (x_out, float(step))
    return table


LANDMARKS: Mapping[str, tuple[float, float]] = MappingProxyType(_build_landmarks())
GOALS = ("g l", "g r")

# Each line as its two end points ((x0, y0), (x1, y1)), and the direction (degrees) of its
# normal pointing out of the pitch.
LINES: Mapping[str, tuple[tuple[float, float], tuple[float, float]]] = MappingProxyType(
    {
        "l t": ((-HALF_LENGTH, -HALF_WIDTH), (HALF_LENGTH, -HALF_WIDTH)),
        "l b": ((-HALF_LENGTH, HALF_WIDTH), (HALF_LENGTH, HALF_WIDTH)),
        "l l": ((-HALF_LENGTH, -HALF_WIDTH), (-HALF_LENGTH, HALF_WIDTH)),
        "l r": ((HALF_LENGTH, -HALF_WIDTH), (HALF_LENGTH, HALF_WIDTH)),
    }
)
LINE_NORMALS: Mapping[str, float] = MappingProxyType(
    {"l t": -90.0, "l b": 90.0, "l l": 180.0, "l r": 0.0}
)


def line_head_direction(name: str, direction: float) -> float:
    """Global head direction (degrees, in [-180, 180)) of a player inside the pitch that sees
    line `name` at `direction`, as the server computes it (visualsenderplayer.cpp `sendLine`).

    The server reports `direction` = a - 90 for a in (0, 90) and a + 90 for a in (-90, 0], where
    a = normal - head is the angle from the line of sight to the line's outward normal.

    >>> line_head_direction("l b", -32.0)  # a = 58: looking 32 degrees towards +y
    32.0
    """
    to_normal = direction + 90.0 if direction <= 0.0 else direction - 90.0
    return (LINE_NORMALS[name] - to_normal + 180.0) % 360.0 - 180.0
