"""A naive rcssserver team, the counterpart of football_env's `naive` bot: chase the ball, and
when it is within kicking distance kick it at the centre of the opponents' goal.

    players = [NaivePlayer(side=p.side or "l") for p in clients.players]
    cycle = clients.current()
    while ...:
        cycle = clients.step([player.act(messages) for player, messages
                              in zip(players, cycle.players)])

Each cycle a player decides from its own messages only (sense_body, and see every second
cycle at normal view width):

| situation (from the latest see)          | command                                      |
|------------------------------------------|----------------------------------------------|
| ball within `kickable_distance`          | `(kick 100 DIR)`, DIR towards the goal centre |
| ball seen more than `aim_tolerance` off  | `(turn DIR)` towards the ball                |
| ball seen ahead                          | `(dash 100)`                                 |
| ball not seen                            | `(turn 60)`: look for it                     |
| no see this cycle                        | repeat a dash or search turn, else nothing   |

The goal direction comes from the player's pose (`perception.localisation.Localiser`), or
from the goal itself when it is in view; directions in see are from the head, so the body
direction adds the neck angle. `decide` gives the same command as a `BodyCommand` (how
`RcssGame` plays a scripted side, `RcssEnvConfig.scripted`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from rcss_bridge.contract.actions import NO_COMMAND, BodyCommand
from rcss_bridge.perception.localisation import (
    DEFAULT_PLAYER_DECAY,
    Localiser,
    Pose,
    normalize_angle,
)
from rcss_bridge.protocol.landmarks import LANDMARKS
from rcss_bridge.protocol.messages import Message, See, SenseBody, Side, latest

# player_size 0.3 + kickable_margin 0.7 + ball_size 0.085 of player_type 0, a little less
KICKABLE_DISTANCE = 1.0
AIM_TOLERANCE = 10.0  # degrees off the ball before the player turns instead of dashing
SEARCH_TURN = 60.0
KICK_POWER = 100.0
DASH_POWER = 100.0
OPPONENT_GOAL: dict[Side, str] = {"l": "g r", "r": "g l"}
SEARCH = BodyCommand("turn", SEARCH_TURN)


def kick_direction(*, pose: Pose, goal: tuple[float, float]) -> float:
    """The kick direction (degrees, relative to the body) that aims at `goal`.

    >>> kick_direction(pose=Pose(0.0, 0.0, head=30.0, neck=-60.0, landmarks=2), goal=(10.0, 10.0))
    -45.0
    """
    to_goal = math.degrees(math.atan2(goal[1] - pose.y, goal[0] - pose.x))
    return normalize_angle(to_goal - pose.body)


class NaivePlayer:
    """One player of the naive team; `act` maps this cycle's messages to its command."""

    def __init__(
        self,
        *,
        side: Side,
        player_decay: float = DEFAULT_PLAYER_DECAY,
        kickable_distance: float = KICKABLE_DISTANCE,
        aim_tolerance: float = AIM_TOLERANCE,
    ) -> None:
        self.goal_name = OPPONENT_GOAL[side]
        self.goal = LANDMARKS[self.goal_name]
        self.kickable_distance = kickable_distance
        self.aim_tolerance = aim_tolerance
        self.localiser = Localiser(player_decay=player_decay)
        self.last_command = NO_COMMAND

    def reset(self, *, x: float, y: float, body: float) -> None:
        """A new start where the trainer placed the player (server frame, body in degrees)."""
        self.localiser.reset(x=x, y=y, body=body)
        self.last_command = NO_COMMAND

    def act(self, messages: Sequence[Message]) -> str:
        """This cycle's command text (`""`: none)."""
        return self.decide(messages).text()

    def decide(self, messages: Sequence[Message]) -> BodyCommand:
        """This cycle's command."""
        body = latest(messages, SenseBody)
        see = latest(messages, See)
        if body is None:
            return NO_COMMAND
        pose = self.localiser.update(body, see)
        if see is None:
            command = self.last_command if self._repeatable(self.last_command) else NO_COMMAND
        else:
            command = self._decide(body, see, pose)
        self.last_command = command
        return command

    def _decide(self, body: SenseBody, see: See, pose: Pose | None) -> BodyCommand:
        ball = see.ball
        if ball is None:
            return SEARCH
        if ball.distance <= self.kickable_distance:
            return BodyCommand("kick", KICK_POWER, self._goal_direction(body, see, pose))
        to_ball = normalize_angle(ball.direction + body.head_angle)  # relative to the body
        if abs(to_ball) > self.aim_tolerance:
            return BodyCommand("turn", to_ball)
        return BodyCommand("dash", DASH_POWER)

    def _goal_direction(self, body: SenseBody, see: See, pose: Pose | None) -> float:
        """Where the opponents' goal is, relative to the body: seen, else from the pose."""
        for landmark in see.landmarks:
            if landmark.name == self.goal_name:
                return normalize_angle(landmark.direction + body.head_angle)
        if pose is not None:
            return kick_direction(pose=pose, goal=self.goal)
        return 0.0

    @staticmethod
    def _repeatable(command: BodyCommand) -> bool:
        return command.kind == "dash" or command == SEARCH
