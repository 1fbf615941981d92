"""`GamePlayers.command` without a server: where a `simple` action's kick sends the ball."""

from __future__ import annotations

import math

import numpy as np
import pytest

from football_env.params import EnvParams
from rcss_bridge.contract.actions import ActionLimits
from rcss_bridge.contract.episode import Placement
from rcss_bridge.contract.observe import Truth
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.players import GamePlayers

# server frame: home (left) at (30, 10) facing 90 degrees, away at (-30, -10) facing 0
POS = np.array([(30.0, 10.0), (-30.0, -10.0)])
BODY = np.array([90.0, 0.0])


def kick_of(p: int, kick_aim: str) -> tuple[float, float]:
    """Player p's (power, direction) when the ball lies 0.5 in front of it."""
    players = GamePlayers(
        RcssEnvConfig(params=EnvParams.rcss(1, kick_aim=kick_aim), action_mode="simple")
    )
    body = math.radians(BODY[p])
    ball = POS[p] + 0.5 * np.array([math.cos(body), math.sin(body)])
    players.place(Placement(pos=POS, body=BODY, ball=ball))
    truth = Truth(pos=POS, body=BODY, vel=np.zeros((2, 2)), ball_pos=ball, ball_vel=np.zeros(2))
    text, turned = players.command(p, np.array([1.0, 0.0]), truth=truth, limits=ActionLimits())
    kind, power, direction = text.strip("()").split()
    assert (kind, turned) == ("kick", 0.0)
    return float(power), float(direction)


def test_a_simple_kick_goes_ahead_by_default():
    assert kick_of(0, "ahead") == (100.0, 0.0)
    assert kick_of(1, "ahead") == (100.0, 0.0)


def test_a_simple_kick_aimed_at_the_goal_takes_the_goal_its_side_attacks():
    # home attacks the right goal (52.5, 0): atan2(-10, 22.5) = -23.96 degrees, body 90
    assert kick_of(0, "goal") == pytest.approx((100.0, math.degrees(math.atan2(-10, 22.5)) - 90))
    # away attacks the left goal (-52.5, 0): atan2(10, -22.5) = 156.04 degrees, body 0
    assert kick_of(1, "goal") == pytest.approx((100.0, math.degrees(math.atan2(10, -22.5))))
