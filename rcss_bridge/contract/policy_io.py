"""What passes between the policy and the players of an `RcssGame` in one cycle.

- `player_command`: one player's action, or its script's decision from its own messages of
  the last cycle (a `PlayerScript` such as `rcss_bridge.naive.NaivePlayer`), as the one body
  command it sends (`contract.actions`), with the football_env `[move, rotate]` equivalent
  that the observations report as its last action, the rotation a `simple` action still
  owes and the body turn its `Localiser` is told
- `team_observation`: one team's observation from what its players know (their estimated
  poses and, for `vision="see"`, what they saw within the last view period) and the critic's
  global state from the trainer's true state (`rcss_bridge.contract.observe`)

Both are pure: `RcssGame` keeps the per-player state and passes in what they need.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from football_env.observation import GlobalState, Observation
from rcss_bridge.contract import actions as A
from rcss_bridge.contract.frames import Scales
from rcss_bridge.contract.observe import (
    Truth,
    Vision,
    cone_view,
    global_state,
    pack,
    see_view,
    self_features,
)
from rcss_bridge.perception.localisation import Pose
from rcss_bridge.perception.see import PlayerKey, SeenWorld
from rcss_bridge.protocol.messages import Message, Side


class PlayerScript(Protocol):
    """A player that decides its own command each cycle from its messages of the last one."""

    def decide(self, messages: Sequence[Message]) -> A.BodyCommand: ...


@dataclass(frozen=True)
class Sent:
    """One player's command of one cycle and what it did to the player's records."""

    text: str  # the command's text ("": none)
    action: np.ndarray  # [2] float64, the football_env [move, rotate] it amounts to
    owed: float  # `simple` mode: the rotation (degrees) still to turn; otherwise as given
    turned: float  # the body turn (degrees) the command asks for


def player_command(
    *,
    action: np.ndarray,
    script: PlayerScript | None,
    messages: Sequence[Message],
    mode: A.ActionMode,
    speed: float,
    owed: float,
    kickable: bool,
    limits: A.ActionLimits,
    kick_power: float,
    kick_direction: float = 0.0,
) -> Sent:
    """The command of a player with `action [A]` (ignored when `script` plays it, deciding
    from `messages`, its last cycle), sent at `speed` (its last sense_body) with `owed`
    degrees still to turn and the ball `kickable` or not; a `simple` kick goes
    `kick_direction` degrees off the body."""
    if script is not None or mode == "hybrid":
        command = (
            script.decide(messages)
            if script is not None
            else A.hybrid_command(action=action, limits=limits)
        )
        played = np.array(A.equivalent_action(command=command, speed=speed, limits=limits))
    else:
        command, owed = A.simple_command(
            move=float(action[0]),
            rotate=float(action[1]),
            owed=owed,
            speed=speed,
            kickable=kickable,
            limits=limits,
            kick_power=kick_power,
            kick_direction=kick_direction,
        )
        played = np.clip(action, -1.0, 1.0)
    turned = A.body_turn(command=command, speed=speed, inertia_moment=limits.inertia_moment)
    return Sent(text=command.text(), action=played, owed=owed, turned=turned)


def team_observation(
    *,
    truth: Truth,
    own: np.ndarray,
    opp: np.ndarray,
    side: Side,
    poses: Sequence[Pose | None],
    worlds: Sequence[SeenWorld | None],
    now: int,
    keys: Sequence[PlayerKey],
    last_action: np.ndarray,
    start: np.ndarray,
    remaining: float,
    vision: Vision,
    view_period: int,
    scales: Scales,
) -> tuple[Observation, GlobalState]:
    """The observation (each key `[N, ...]`) and global state of the team whose players are
    `own [N]` (indices into the game's `[P]` players; `opp [N_opp]` the others), playing on
    `side`, at server cycle `now`.

    `poses [N]` and `worlds [N]` are the team's estimated poses and last sees (a see older
    than `view_period` cycles counts as none); `keys [P]` names the game's players,
    `last_action [P, 2]` and `start [P, 2]` (server frame) are every player's, `remaining`
    is the fraction of the episode left.
    """
    est_pos = np.array([(q.x, q.y) if q else (0.0, 0.0) for q in poses]).reshape(-1, 2)
    est_body = np.array([q.body if q else 0.0 for q in poses])  # [N]
    me = self_features(
        pos=est_pos,
        body=est_body,
        last_action=last_action[own],
        start=start[own],
        remaining=remaining,
        side=side,
        scales=scales,
    )
    if vision == "cone":
        ball, entities, mask = cone_view(
            truth=truth, own=own, opp=opp, last_action=last_action, scales=scales
        )
    else:
        fresh = [
            world if world is not None and now - world.cycle < view_period else None
            for world in worlds
        ]
        ball, entities, mask = see_view(
            worlds=fresh,
            now=now,
            origin=est_pos,
            body=est_body,
            keys=keys,
            own=own,
            opp=opp,
            last_action=last_action,
            scales=scales,
        )
    glob = global_state(
        truth=truth,
        own=own,
        opp=opp,
        start=start,
        last_action=last_action,
        remaining=remaining,
        side=side,
        scales=scales,
    )
    return pack(me, ball, entities, mask, len(own) - 1), glob
