"""`GamePlayers`: what one `RcssGame` knows of each of its players and sends for them.

Players are home then away (`members`). Each has its own estimate of where it is (a
`Localiser`, fed by its `sense_body` and `see`), of what it saw (`SeenWorld`), its messages
of the last cycle, the `[move, rotate]` action it last played, and, on a scripted side, the
`NaivePlayer` that decides for it. A cycle goes through it twice: `command` turns each
player's action into its command text before the cycle, `take_in` reads what each player's
client received after it, and `observe` builds a team's observations from all of that.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from football_env.observation import GlobalState, Observation
from rcss_bridge.contract import actions as A
from rcss_bridge.contract.episode import Placement
from rcss_bridge.contract.frames import Scales
from rcss_bridge.contract.observe import Truth
from rcss_bridge.contract.policy_io import player_command, team_observation
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.naive import OPPONENT_GOAL, NaivePlayer, kick_direction
from rcss_bridge.perception.localisation import Localiser, Pose, polar_offset
from rcss_bridge.perception.see import PlayerKey, SeenWorld, seen_world
from rcss_bridge.protocol.landmarks import LANDMARKS
from rcss_bridge.protocol.messages import Message, See, SenseBody, Side, latest

SIDES: tuple[Side, Side] = ("l", "r")
GOALS = {side: LANDMARKS[OPPONENT_GOAL[side]] for side in SIDES}  # the goal each side attacks


class GamePlayers:
    """The players of one game: `config`'s teams at `config.params.team_sizes`."""

    def __init__(self, config: RcssEnvConfig) -> None:
        self.config = config
        n_home, n_away = config.params.team_sizes
        p = self.n_players = n_home + n_away
        self.members = (np.arange(n_home), np.arange(n_home, p))
        home, away = config.teams
        self.keys: list[PlayerKey] = [(home, u) for u in range(1, n_home + 1)] + [
            (away, u) for u in range(1, n_away + 1)
        ]  # [P] (team name, unum)
        self.ours = np.array(
            [
                player
                for team, members in enumerate(self.members)
                if config.externals[team] is None
                for player in members
            ]
        )  # [P_ours] the players these clients play (not an external team's), in their order
        self.localisers = [Localiser() for _ in range(p)]
        self.worlds: list[SeenWorld | None] = [None] * p
        self.messages: list[tuple[Message, ...]] = [()] * p  # [P] each player's last cycle
        self.start = np.zeros((p, 2))  # [P, 2] server frame, where the last kick-off put them
        self.last_action = np.zeros((p, 2), dtype=np.float32)  # [P, 2] as [move, rotate]
        # [P, 2] the `[move, rotate]` equivalents of the commands the last step sent (a
        # scripted side's included; zero for an external team's)
        self.played = np.zeros((p, 2), dtype=np.float32)
        self.scripts = [
            NaivePlayer(side=SIDES[team]) if config.scripted[team] == "naive" else None
            for team, members in enumerate(self.members)
            for _ in members
        ]  # [P] the scripted players
        self.speed = np.zeros(p)  # [P] speed in the last sense_body
        self.turns = np.zeros(p, dtype=np.int64)  # [P] turns the server has executed
        self.owed = np.zeros(p)  # [P] simple mode: rotation not yet turned, degrees

    def team_of(self, p: int) -> int:
        return 0 if p < len(self.members[0]) else 1

    def place(self, placement: Placement) -> None:
        """A kick-off put every player where `placement` says: estimates start from there."""
        self.start = placement.pos.copy()
        self.last_action[:] = 0.0
        self.owed[:] = 0.0
        self.speed[:] = 0.0
        self.worlds = [None] * self.n_players
        for p, ((x, y), body) in enumerate(zip(placement.pos, placement.body, strict=True)):
            self.localisers[p].reset(x=float(x), y=float(y), body=float(body))
            script = self.scripts[p]
            if script is not None:
                script.reset(x=float(x), y=float(y), body=float(body))

    def command(
        self, p: int, action: np.ndarray, *, truth: Truth, limits: A.ActionLimits
    ) -> tuple[str, float]:
        """Player p's command text for `action` (or its script's), and the turn it asks
        for in degrees; records its last action."""
        if self.config.externals[self.team_of(p)] is not None:
            self.last_action[p], self.owed[p] = 0.0, 0.0
            return "", 0.0  # the external team's own program plays it
        distance = np.linalg.norm(truth.ball_pos - truth.pos[p])
        sent = player_command(
            action=action,
            script=self.scripts[p],
            messages=self.messages[p],
            mode=self.config.action_mode,
            speed=float(self.speed[p]),
            owed=float(self.owed[p]),
            kickable=bool(distance <= limits.kickable_distance),
            limits=limits,
            kick_power=self.config.kick_power,
            kick_direction=self._kick_direction(p, truth),
        )
        self.last_action[p], self.owed[p] = sent.action, sent.owed
        return sent.text, sent.turned

    def _kick_direction(self, p: int, truth: Truth) -> float:
        """Where player p's `simple` kick goes, degrees off its body: ahead, or with
        `kick_aim="goal"` at the opponents' goal centre as its own pose estimate places it
        (the trainer's truth until it has one)."""
        if self.config.params.kick_aim != "goal":
            return 0.0
        pose = self.localisers[p].pose
        if pose is None:
            x, y = truth.pos[p]
            pose = Pose(float(x), float(y), float(truth.body[p]), 0.0, landmarks=0)
        return kick_direction(pose=pose, goal=GOALS[SIDES[self.team_of(p)]])

    def take_in(
        self,
        received: Sequence[tuple[Message, ...]],
        *,
        ours: np.ndarray,
        turned: np.ndarray,
        cycle: int,
    ) -> None:
        """What the clients of players `ours` received in server cycle `cycle` (`received`,
        in that order), the turns `turned [P]` they were sent: each one's estimates."""
        self.messages = [()] * self.n_players
        for p, messages in zip(ours, received, strict=True):
            self.messages[p] = messages
            body = latest(messages, SenseBody)
            if body is None:
                continue
            see = latest(messages, See)
            # a turn the server did not execute (a tackling player is frozen) turned nothing
            executed = body.counts.turn > self.turns[p]
            self.turns[p] = body.counts.turn
            turn = float(turned[p]) if executed else 0.0
            pose = self.localisers[p].update(body, see, turned=turn)
            self.speed[p] = body.speed
            if see is not None and pose is not None:
                own_vel = polar_offset(body.speed, pose.head + (body.speed_dir or 0.0))
                self.worlds[p] = seen_world(see=see, pose=pose, own_vel=own_vel, cycle=cycle)

    def observe(
        self,
        team: int,
        *,
        truth: Truth,
        keys: Sequence[PlayerKey],
        scales: Scales,
        now: int,
        remaining: float,
    ) -> tuple[Observation, GlobalState]:
        """`team`'s observations (each player's view) and the critic's state (the truth)."""
        own = self.members[team]
        return team_observation(
            truth=truth,
            own=own,
            opp=self.members[1 - team],
            side=SIDES[team],
            poses=[self.localisers[p].pose for p in own],
            worlds=[self.worlds[p] for p in own],
            now=now,
            keys=keys,
            last_action=self.last_action,
            start=self.start,
            remaining=remaining,
            vision=self.config.vision,
            view_period=self.config.view_period,
            scales=scales,
        )
