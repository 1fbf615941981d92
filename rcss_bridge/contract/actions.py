"""Agent actions as rcssserver body commands: the `hybrid` and `simple` action modes.

One body command per player and cycle (dash, kick, tackle or turn), as the server allows.

`hybrid` (the paper's Table 1 shape), 11 values in [-1, 1]:

| index | meaning                                    | scaled to (server_param)            |
|-------|--------------------------------------------|-------------------------------------|
| 0-4   | selectors: dash, kick, tackle, turn, no-op | the largest wins (ties: the first)  |
| 5     | dash power                                 | [min_dash_power, max_dash_power]    |
| 6     | dash direction                             | [min_dash_angle, max_dash_angle]    |
| 7     | kick power                                 | [minpower, maxpower]                |
| 8     | kick direction                             | [minmoment, maxmoment]              |
| 9     | tackle direction                           | [-180, 180] (protocol >= 12: angle) |
| 10    | turn moment                                | [minmoment, maxmoment]              |

Each value maps linearly, -1 to the low end and 1 to the high end (a dash power of -1 is
`min_dash_power`, 0 in rcssserver 19: backwards is a dash direction of 180).

`simple`, `[move, rotate]` as in football_env, where a step turns the heading by
0.4 · rotate radians clockwise (positive rotate) and moves 2 · move along it. rcssserver gives
one command a cycle, so the rotation is owed until it is turned (`simple_command`):

1. owed += degrees(0.4) · rotate (server degrees: positive is clockwise, as in football_env)
2. a turn is due when |owed| reaches one full step (22.9 degrees): `(turn M)` with
   M = owed · (1 + inertia_moment · speed), the moment the server's inertia divides back to
   `owed` (clipped to [minmoment, maxmoment]); what the clip leaves stays owed
3. else, when the ball is kickable (`kickable`, from the trainer's true state), a kick of
   `kick_power` towards the facing direction: the ball goes where the player looks; with
   `EnvParams.kick_aim="goal"` towards the centre of the opponents' goal as the player's
   own pose estimate places it (`kick_direction`), as `rcss_naive` kicks
4. else a dash of |move| · max_dash_power, forwards (move > 0) or backwards (direction 180)
5. else (move = 0) the owed rotation is turned, or nothing is sent

Each command's football_env equivalent `[move, rotate]` (`equivalent_action`) fills the
"last action" features of the observation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np
from gymnasium import spaces

from rcss_bridge.perception.localisation import turn_angle
from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import ParamValue

ActionMode: TypeAlias = Literal["hybrid", "simple"]
ACTION_MODES: tuple[ActionMode, ...] = ("hybrid", "simple")
CommandKind: TypeAlias = Literal["dash", "kick", "tackle", "turn", "none"]

SELECTORS: tuple[CommandKind, ...] = ("dash", "kick", "tackle", "turn", "none")
DASH_POWER, DASH_DIRECTION, KICK_POWER, KICK_DIRECTION, TACKLE_DIRECTION, TURN_MOMENT = range(
    len(SELECTORS), len(SELECTORS) + 6
)
HYBRID_SIZE = len(SELECTORS) + 6  # 11
SIMPLE_SIZE = 2  # move, rotate
TURN_SPEED = 0.4  # football_env radians per step at |rotate| = 1
TURN_STEP = math.degrees(TURN_SPEED)  # 22.918 degrees
BACKWARDS = 180.0  # dash direction of a backward dash


@dataclass(frozen=True)
class ActionLimits:
    """The server's command ranges (rcssserver 19 defaults) and what turning depends on."""

    dash_power: tuple[float, float] = (0.0, 100.0)
    dash_direction: tuple[float, float] = (-180.0, 180.0)
    kick_power: tuple[float, float] = (-100.0, 100.0)
    kick_direction: tuple[float, float] = (-180.0, 180.0)
    tackle_direction: tuple[float, float] = (-180.0, 180.0)
    turn_moment: tuple[float, float] = (-180.0, 180.0)
    inertia_moment: float = 5.0
    kickable_distance: float = 1.085  # player_size + ball_size + kickable_margin

    @classmethod
    def from_server(
        cls, server_param: Mapping[str, ParamValue], player_type: Mapping[str, ParamValue]
    ) -> ActionLimits:
        """The ranges of `server_param` and of the players' type (type 0 if homogeneous)."""

        def pair(low: str, high: str, default: tuple[float, float]) -> tuple[float, float]:
            return float(server_param.get(low, default[0])), float(
                server_param.get(high, default[1])
            )

        kickable = (
            float(player_type.get("player_size", 0.3))
            + float(player_type.get("kickable_margin", 0.7))
            + float(server_param.get("ball_size", 0.085))
        )
        return cls(
            dash_power=pair("min_dash_power", "max_dash_power", cls.dash_power),
            dash_direction=pair("min_dash_angle", "max_dash_angle", cls.dash_direction),
            kick_power=pair("minpower", "maxpower", cls.kick_power),
            kick_direction=pair("minmoment", "maxmoment", cls.kick_direction),
            turn_moment=pair("minmoment", "maxmoment", cls.turn_moment),
            inertia_moment=float(player_type.get("inertia_moment", cls.inertia_moment)),
            kickable_distance=kickable,
        )


@dataclass(frozen=True)
class BodyCommand:
    """One body command: `value` is the dash/kick power or the turn moment, `direction`
    the dash, kick or tackle direction (degrees from the body, clockwise)."""

    kind: CommandKind
    value: float = 0.0
    direction: float = 0.0

    def text(self) -> str:
        """The command as the server reads it (`""` for no command)."""
        if self.kind == "dash":
            return commands.dash(self.value, self.direction or None)
        if self.kind == "kick":
            return commands.kick(self.value, self.direction)
        if self.kind == "tackle":
            return commands.tackle(self.direction)
        if self.kind == "turn":
            return commands.turn(self.value)
        return ""


NO_COMMAND = BodyCommand("none")


def action_space(mode: ActionMode) -> spaces.Box:
    """One player's action space in `mode`."""
    size = HYBRID_SIZE if mode == "hybrid" else SIMPLE_SIZE
    return spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)


def scale(*, value: float, low: float, high: float) -> float:
    """`value` in [-1, 1] (clipped) mapped linearly onto [low, high].

    >>> scale(value=0.5, low=0.0, high=100.0)  # 0 + (0.5 + 1) / 2 * 100
    75.0
    """
    return low + (min(max(float(value), -1.0), 1.0) + 1.0) / 2.0 * (high - low)


def hybrid_command(*, action: np.ndarray, limits: ActionLimits) -> BodyCommand:
    """The body command of a `hybrid` action `[11]` (layout in the module docstring)."""
    if action.shape != (HYBRID_SIZE,):
        raise ValueError(f"a hybrid action has shape ({HYBRID_SIZE},), got {action.shape}")
    kind = SELECTORS[int(np.argmax(action[: len(SELECTORS)]))]
    if kind == "dash":
        return BodyCommand(
            "dash",
            scale(value=action[DASH_POWER], low=limits.dash_power[0], high=limits.dash_power[1]),
            scale(value=action[DASH_DIRECTION], low=limits.dash_direction[0],
                  high=limits.dash_direction[1]),
        )  # fmt: skip
    if kind == "kick":
        return BodyCommand(
            "kick",
            scale(value=action[KICK_POWER], low=limits.kick_power[0], high=limits.kick_power[1]),
            scale(value=action[KICK_DIRECTION], low=limits.kick_direction[0],
                  high=limits.kick_direction[1]),
        )  # fmt: skip
    if kind == "tackle":
        low, high = limits.tackle_direction
        return BodyCommand("tackle", direction=scale(value=action[TACKLE_DIRECTION], low=low,
                                                     high=high))  # fmt: skip
    if kind == "turn":
        low, high = limits.turn_moment
        return BodyCommand("turn", scale(value=action[TURN_MOMENT], low=low, high=high))
    return NO_COMMAND


def hybrid_action(*, command: BodyCommand, limits: ActionLimits) -> np.ndarray:
    """A `hybrid` action `[11]` that `hybrid_command` maps back to `command` (its selector 1,
    the others -1, its parameters scaled back; the rest 0): scripted rcss players can act
    through the env."""

    def unscale(value: float, bounds: tuple[float, float]) -> float:
        low, high = bounds
        return 2.0 * (value - low) / (high - low) - 1.0

    action = np.zeros(HYBRID_SIZE)
    action[: len(SELECTORS)] = -1.0
    action[SELECTORS.index(command.kind)] = 1.0
    if command.kind == "dash":
        action[DASH_POWER] = unscale(command.value, limits.dash_power)
        action[DASH_DIRECTION] = unscale(command.direction, limits.dash_direction)
    elif command.kind == "kick":
        action[KICK_POWER] = unscale(command.value, limits.kick_power)
        action[KICK_DIRECTION] = unscale(command.direction, limits.kick_direction)
    elif command.kind == "tackle":
        action[TACKLE_DIRECTION] = unscale(command.direction, limits.tackle_direction)
    elif command.kind == "turn":
        action[TURN_MOMENT] = unscale(command.value, limits.turn_moment)
    return np.clip(action, -1.0, 1.0)


def simple_command(
    *,
    move: float,
    rotate: float,
    owed: float,
    speed: float,
    kickable: bool,
    limits: ActionLimits,
    kick_power: float,
    kick_direction: float = 0.0,
) -> tuple[BodyCommand, float]:
    """The body command of a `simple` action and the rotation (degrees) still owed after it.

    `owed` is what earlier actions left unturned, `speed` the player's speed in its last
    sense_body (the server divides a turn's moment by 1 + inertia_moment · speed); a kick
    goes `kick_direction` degrees off the body (0: ahead).
    """
    move = min(max(float(move), -1.0), 1.0)
    owed = owed + TURN_STEP * min(max(float(rotate), -1.0), 1.0)
    if abs(owed) >= TURN_STEP or (move == 0.0 and owed != 0.0):
        inertia = 1.0 + limits.inertia_moment * speed
        low, high = limits.turn_moment
        moment = min(max(owed * inertia, low), high)
        left = owed - moment / inertia
        return BodyCommand("turn", moment), 0.0 if abs(left) < 1e-9 else left
    if kickable:
        return BodyCommand("kick", kick_power, kick_direction), owed
    if move != 0.0:
        power = abs(move) * limits.dash_power[1]
        return BodyCommand("dash", power, 0.0 if move > 0.0 else BACKWARDS), owed
    return NO_COMMAND, owed


def body_turn(*, command: BodyCommand, speed: float, inertia_moment: float) -> float:
    """How far (degrees) `command` turns the body, given the speed it was sent at."""
    if command.kind != "turn":
        return 0.0
    return turn_angle(moment=command.value, speed=speed, inertia_moment=inertia_moment)


def equivalent_action(
    *, command: BodyCommand, speed: float, limits: ActionLimits
) -> tuple[float, float]:
    """football_env's `[move, rotate]` closest to `command` (the "last action" features):
    a dash moves by its power fraction along its direction's cosine, a turn rotates by its
    effective angle over 0.4 rad (clipped to [-1, 1]), anything else is (0, 0).

    >>> equivalent_action(command=BodyCommand("dash", 50.0, 180.0), speed=0.0,
    ...                   limits=ActionLimits())
    (-0.5, 0.0)
    """
    if command.kind == "dash":
        fraction = command.value / limits.dash_power[1]
        return fraction * math.cos(math.radians(command.direction)), 0.0
    if command.kind == "turn":
        turned = body_turn(command=command, speed=speed, inertia_moment=limits.inertia_moment)
        return 0.0, min(max(turned / TURN_STEP, -1.0), 1.0)
    return 0.0, 0.0
