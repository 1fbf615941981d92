"""`RcssGame`: one game on its own rcssserver, in the arrays of football_env's contract.

    game = RcssGame(RcssEnvConfig(params=EnvParams.for_team_size(2)))
    out = game.reset(rng)                       # starts the server on the first call
    while not out.done:
        out = game.step(actions, rng)           # [P, A]: home players, then away
    game.close()

Players are home (the left team, unums 1..N) then away; one `step` is one server cycle.
What happens in a step, in order:

1. each player's action becomes one body command (`contract.policy_io`); the trainer sends
   what the previous cycle left to do (putting the ball back in play after a set piece)
2. the server runs the cycle; the trainer's `see_global` is the true state, each player's
   `sense_body` and `see` update its `Localiser` (the turn it was sent is passed on) and, for
   `vision="see"`, what it knows of the others
3. rewards from the true state and the referee's goal calls; after a goal the trainer sets up
   a kick-off in one more cycle (players idle), so the step returns the kick-off, as
   football_env does
4. the observations (`rcss_bridge.contract.policy_io`) of both teams and the critic's global states

`step` is `send` then `receive`: `RCSSVectorEnv` sends every game's commands before it waits
for any, so the servers run their cycles at the same time.

A side that `RcssEnvConfig.scripted` names is played by that scripted team (`NaivePlayer`,
deciding from its own messages of the last cycle): its rows of `actions` are ignored.
`played [P, 2]` holds the football_env `[move, rotate]` equivalents of every command the
last step sent, a scripted side's included.

A side named `"ext=/path/to/start.sh"` is an external RoboCup team (`ExternalTeam`): its own
program, launched against this server when the clients connect (and again after a restart),
stopped by `close` and after a failure. The trainer places its players at every kick-off
like any others; the env sees them only in the trainer's true state, so that side's
observations are not its players' views and its `played` rows are zero.

Failures: a dead server, a timeout or a refused datagram ends the episode (`GameStep.failed`
says why, with the last observations and zero rewards); `reset` then restarts the server on
new ports and connects again. Missed cycles (`RcssMissedCycle`: the server ran a cycle without
some commands) are not failures: the merged messages of the skipped cycles are used (the
latest sense_body, see and see_global, every referee call) and `GameStep.missed_cycles`
counts them; the episode clock counts steps, not server cycles.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from football_env.observation import GlobalState, Observation
from rcss_bridge.contract import actions as A
from rcss_bridge.contract.episode import (
    Placement,
    RefereeCalls,
    goal_rewards,
    play_mode,
    referee_calls,
    reset_commands,
    restart_commands,
    restore_commands,
    shaped_rewards,
    skips_set_pieces,
    spawn,
)
from rcss_bridge.contract.frames import Scales
from rcss_bridge.contract.observe import Truth, truth_from_view
from rcss_bridge.contract.policy_io import player_command, team_observation
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.naive import NaivePlayer
from rcss_bridge.perception.localisation import Localiser, polar_offset
from rcss_bridge.perception.see import SeenWorld, seen_world
from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import Message, See, SeeGlobal, SenseBody, Side
from rcss_bridge.protocol.playmodes import PlayMode
from rcss_bridge.server.clients import RcssMissedCycle, RcssTimeout, SyncClients, latest
from rcss_bridge.server.endpoint import ClientEndpoint
from rcss_bridge.server.external import ExternalTeam
from rcss_bridge.server.process import RcssError, RcssServer

logger = logging.getLogger(__name__)

SIDES: tuple[Side, Side] = ("l", "r")
FAILURES = (RcssError, OSError)  # RcssServerDied, RcssTimeout, RcssDisconnected, socket errors


@dataclass(frozen=True)
class _Sent:
    """A cycle between `RcssGame.send` and `receive`."""

    before: Truth  # the true state the actions were chosen in
    turned: np.ndarray  # [P] the turn each command asked for, degrees
    error: BaseException | None  # why sending failed (the episode ends in receive)


@dataclass(frozen=True)
class GameStep:
    """One step of one game; tuples are indexed by team (home, away)."""

    obs: tuple[Observation, Observation]  # each key [N_team, ...]
    global_state: tuple[GlobalState, GlobalState]  # each key [...]
    reward: np.ndarray  # [P] float32, home players then away
    goals: np.ndarray  # [2] int64, goals of (home, away) in this step
    score: np.ndarray  # [2] int64, the score after this step
    done: bool  # the episode ended (its length reached, or `failed`)
    failed: str | None = None  # why the server broke off the episode
    missed_cycles: int = 0  # server cycles that ran without all commands in this step


class RcssGame:
    """One game: its server, the clients and each player's estimate of where it is."""

    def __init__(self, config: RcssEnvConfig | None = None) -> None:
        self.config = config or RcssEnvConfig()
        self.params = self.config.params
        self.server = RcssServer(self.config.server)  # RcssBinaryNotFound without a binary
        self.clients: SyncClients | None = None
        n_home, n_away = self.params.team_sizes
        home, away = self.config.teams
        self.keys = [(home, u) for u in range(1, n_home + 1)] + [
            (away, u) for u in range(1, n_away + 1)
        ]
        self.n_players = n_home + n_away
        self.members = (np.arange(n_home), np.arange(n_home, self.n_players))
        self.scales = Scales()
        self.limits = A.ActionLimits()
        p = self.n_players
        self.localisers = [Localiser() for _ in range(p)]
        self.worlds: list[SeenWorld | None] = [None] * p
        self.messages: list[tuple[Message, ...]] = [()] * p  # [P] each player's last cycle
        self.start = np.zeros((p, 2))  # [P, 2] server frame, where the last kick-off put them
        self.last_action = np.zeros((p, 2), dtype=np.float32)  # [P, 2] as [move, rotate]
        self.played = np.zeros((p, 2), dtype=np.float32)  # [P, 2] the last step's, kept
        self.scripts = [
            NaivePlayer(side=SIDES[team]) if self.config.scripted[team] == "naive" else None
            for team, members in enumerate(self.members)
            for _ in members
        ]  # [P] the scripted players
        self.guest: ExternalTeam | None = None  # an external team's program, if one plays
        for team, script in enumerate(self.config.externals):
            if script is not None:
                size = self.params.team_sizes[team]
                self.guest = ExternalTeam(script, name=self.config.teams[team], size=size)
        self.ours = np.array(
            [
                p
                for team, members in enumerate(self.members)
                if self.config.externals[team] is None
                for p in members
            ]
        )  # [P_ours] the players these clients play, in SyncClients order
        self.speed = np.zeros(p)  # [P] speed in the last sense_body
        self.turns = np.zeros(p, dtype=np.int64)  # [P] turns the server has executed
        self.owed = np.zeros(p)  # [P] simple mode: rotation not yet turned, degrees
        self.truth: Truth | None = None
        self.score = np.zeros(2, dtype=np.int64)
        self.t = 0
        self.cycles = 0  # server cycles since the clients connected
        self.restarts = 0  # servers restarted after a failure
        self._started = False  # the server clock runs
        self._pending: list[str] = []  # trainer commands for the next cycle
        self._last: GameStep | None = None
        self._sent: _Sent | None = None  # a cycle sent and not yet received
        self.mode = PlayMode.BEFORE_KICK_OFF  # the play mode, from the referee's calls
        self._parked: Truth | None = None  # the state `park` left the game in
        self._park_error: BaseException | None = None  # a failure while parked

    # -- episode -------------------------------------------------------------------------

    def reset(self, rng: np.random.Generator) -> GameStep:
        """A fresh episode (starting or restarting the server first if needed)."""
        self.unpark()
        if self._park_error is not None:
            self._drop(self._park_error)
        try:
            if self.clients is None:
                self._connect()
            self.score[:] = 0
            self.t = 0
            self._kick_off(rng, first=self.cycles == 0)
        except FAILURES as error:
            self._drop(error)
            raise
        self._last = self._output(np.zeros(self.n_players, np.float32), np.zeros(2, np.int64))
        return self._last

    def step(self, actions: np.ndarray, rng: np.random.Generator) -> GameStep:
        """One cycle with `actions [P, A]` (A = 11 hybrid, 2 simple), home then away:
        `send`, then `receive`."""
        self.send(actions)
        return self.receive(rng)

    def send(self, actions: np.ndarray) -> None:
        """The first half of `step`: check `actions [P, A]` and send their commands; the
        server runs the cycle while the caller sends to other games' servers. A bad action
        raises ValueError before anything is sent; a failure to send ends the episode in
        `receive`."""
        if self.clients is None or self.truth is None or self._last is None:
            raise RuntimeError("step() before reset(), or after a failure without reset()")
        if self._sent is not None:
            raise RuntimeError("send() twice without receive()")
        size = A.HYBRID_SIZE if self.config.action_mode == "hybrid" else A.SIMPLE_SIZE
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (self.n_players, size):
            raise ValueError(
                f"actions must have shape {(self.n_players, size)}, got {actions.shape}"
            )
        if not np.isfinite(actions).all():
            raise ValueError("actions contain NaN or inf; nothing was sent")
        self.unpark()
        if self._park_error is not None:  # the server failed while parked
            failed, self._park_error = self._park_error, None
            self._sent = _Sent(before=self.truth, turned=np.zeros(self.n_players), error=failed)
            return
        turned = np.zeros(self.n_players)
        texts = [self._command(p, actions[p], turned) for p in range(self.n_players)]
        self.played = self.last_action.copy()
        trainer, self._pending = self._pending, []
        error: BaseException | None = None
        try:
            self._send(texts, trainer)
        except FAILURES as failure:
            error = failure
        self._sent = _Sent(before=self.truth, turned=turned, error=error)

    def receive(self, rng: np.random.Generator) -> GameStep:
        """The second half of `step`: wait for the cycle `send` started and score it."""
        sent, self._sent = self._sent, None
        if sent is None:
            raise RuntimeError("receive() without send()")
        if sent.error is not None:
            return self._fail(sent.error)
        before = sent.before
        try:
            calls, missed = self._receive(sent.turned)
            assert self.truth is not None  # _receive sets it or raises
            goals = np.array(calls.goals, dtype=np.int64)
            reward = goal_rewards(
                goals=calls.goals,
                n_home=self.params.team_sizes[0],
                n_players=self.n_players,
                reward=self.params.goal_reward,
            )
            if self.params.shaping:
                reward += shaped_rewards(
                    before=before,
                    after=self.truth,
                    n_home=self.params.team_sizes[0],
                    params=self.params,
                    scales=self.scales,
                )
            self.score += goals
            self.t += 1
            done = self.t >= self.params.episode_length
            if goals.any() and not done:
                missed += self._kick_off(rng, first=False)
            elif calls.restart is not None and self._skipping():
                self._pending = restart_commands(
                    mode=calls.restart, before=before, scales=self.scales
                )
        except FAILURES as error:
            return self._fail(error)
        self._last = self._output(reward, goals, done=done, missed=missed)
        return self._last

    def park(self) -> None:
        """The caller will not step for a while (a learner update, an evaluation): from now
        on `keep_alive` runs the server's cycles without commands, so that it does not give
        up on the clients, and the next `send` first puts everything back as it was (the
        trainer moves players and ball and restores the play mode, `restore_commands`).
        Stamina recovers meanwhile; what the parked cycles showed is dropped."""
        if self.clients is None or self.truth is None or self._sent is not None:
            return
        if self._parked is None:
            try:
                self.clients.park()
            except FAILURES as error:
                self._park_error = error
            self._parked = self.truth

    def keep_alive(self) -> None:
        """While parked: answer the server's waiting cycles (a failure ends the episode at
        the next step). Safe to call from another thread than the one that steps."""
        if self._parked is None or self._park_error is not None or self.clients is None:
            return
        try:
            self.clients.keep_alive()
        except FAILURES as error:
            self._park_error = error

    def unpark(self) -> None:
        """End `park` (the next `send` does it too): wait for the server's next cycle and
        queue the trainer's commands that restore the parked state."""
        parked, self._parked = self._parked, None
        if parked is None or self._park_error is not None or self.clients is None:
            return
        try:
            self.clients.unpark(timeout_s=self.config.step_timeout_s)
        except FAILURES as error:
            self._park_error = error
            return
        restore = restore_commands(truth=parked, keys=self.keys, mode=self.mode)
        self._pending = [*restore, *self._pending]

    def close(self) -> None:
        """Disconnect and stop the server; safe to repeat."""
        self._parked = None
        self._park_error = None
        if self.clients is not None:
            self.clients.close()
            self.clients = None
        if self.guest is not None:
            self.guest.stop()
        self.server.stop()
        self._started = False

    def set_shaping(self, enabled: bool) -> None:
        self.params = self.params.replace(shaping=bool(enabled))

    def add_trainer_commands(self, texts: list[str]) -> None:
        """Trainer commands (`rcss_bridge.protocol.commands`) to send with the next step: scenarios
        such as a ball placed for a set piece."""
        self._pending.extend(texts)

    def global_state(self, team: int) -> GlobalState:
        """The critic's state of `team` now (the trainer's true state)."""
        if self._last is None:
            raise RuntimeError("global_state() before reset()")
        return self._last.global_state[team]

    # -- server and clients --------------------------------------------------------------

    def _connect(self) -> None:
        if self.server.pid is None:
            self.server.start()
        else:  # after a failure: connecting needs a fresh server
            self.server.restart()
            self.restarts += 1
        ours = tuple(
            0 if script is not None else size
            for script, size in zip(self.config.externals, self.params.team_sizes, strict=True)
        )
        self.clients = SyncClients.connect(
            self.server.ports,
            teams=self.config.teams,
            team_sizes=(ours[0], ours[1]),
            goalies=self.config.goalies,
            liveness=self.server.ensure_alive,
            timeout_s=self.config.connect_timeout_s,
            guest=self.guest,
        )
        self.cycles = 0
        self.turns[:] = 0
        self._started = False
        self._pending = []
        self._read_parameters(self.clients.players[0])

    def _read_parameters(self, player: ClientEndpoint) -> None:
        server = player.server_param.params if player.server_param else {}
        kind = player.player_types.get(0)
        player_type = kind.params if kind else {}
        self.scales = Scales.from_server(server, player_type)
        self.limits = A.ActionLimits.from_server(server, player_type)

    def _drop(self, error: BaseException) -> None:
        """Forget the clients after a failure; the next reset restarts the server."""
        logger.warning("rcss game: %s: %s; the server restarts at the next reset",
                       type(error).__name__, error)  # fmt: skip
        if self.clients is not None:
            self.clients.close()
        if self.guest is not None:
            self.guest.stop()
        self.clients = None
        self.truth = None
        self._sent = None
        self._parked = None
        self._park_error = None

    def _fail(self, error: BaseException) -> GameStep:
        self._drop(error)
        assert self._last is not None
        zero = np.zeros(self.n_players, np.float32)
        last = self._last
        return GameStep(
            obs=last.obs,
            global_state=last.global_state,
            reward=zero,
            goals=np.zeros(2, np.int64),
            score=self.score.copy(),
            done=True,
            failed=f"{type(error).__name__}: {error}",
        )

    def _skipping(self) -> bool:
        return skips_set_pieces(set_pieces=self.config.set_pieces, shaping=self.params.shaping)

    # -- cycles --------------------------------------------------------------------------

    def _kick_off(self, rng: np.random.Generator, *, first: bool) -> int:
        """One cycle in which the trainer sets up a kick-off; players idle (on a fresh
        connection they set their view width). Returns the cycles missed."""
        placement = spawn(
            rng=rng,
            params=self.params,
            half_length=self.scales.half_length,
            half_width=self.scales.half_width,
        )
        trainer = reset_commands(placement=placement, keys=self.keys, start=not self._started)
        view = self.config.view_width
        idle = commands.change_view(view) if first and view != "normal" else ""
        self._place(placement)
        _, missed = self._cycle([idle] * self.n_players, trainer, np.zeros(self.n_players))
        self._started = True
        self._pending = []
        self.mode = PlayMode.PLAY_ON  # reset_commands end in it
        return missed

    def _place(self, placement: Placement) -> None:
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

    def _cycle(
        self, texts: list[str], trainer: list[str], turned: np.ndarray
    ) -> tuple[RefereeCalls, int]:
        """Run one server cycle and take in what it showed: the referee's calls and how
        many cycles the server ran without some client's commands."""
        self._send(texts, trainer)
        return self._receive(turned)

    def _send(self, texts: list[str], trainer: list[str]) -> None:
        """Send `texts [P]` of the players these clients play, and the trainer's commands."""
        assert self.clients is not None
        self.clients.send([texts[p] for p in self.ours], trainer)

    def _receive(self, turned: np.ndarray) -> tuple[RefereeCalls, int]:
        """Wait for the cycle the clients sent and take it in (`_cycle`)."""
        assert self.clients is not None
        missed = 0
        try:
            cycle = self.clients.receive(timeout_s=self.config.step_timeout_s)
        except RcssMissedCycle as skipped:
            cycle, missed = skipped.cycle, skipped.cycles
            logger.debug("rcss game: %s", skipped)
        self.cycles += 1
        self.mode = play_mode(cycle.trainer, self.mode)
        view = latest(cycle.trainer, SeeGlobal)
        if view is None:
            raise RcssTimeout(f"cycle {cycle.index}: no see_global", ["trainer"])
        try:
            self.truth = truth_from_view(view, self.keys)
        except KeyError as missing:
            raise RcssError(f"see_global lacks player {missing}") from None
        self.messages = [()] * self.n_players
        for p, messages in zip(self.ours, cycle.players, strict=True):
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
                self.worlds[p] = seen_world(see=see, pose=pose, own_vel=own_vel, cycle=self.cycles)
        return referee_calls(cycle.trainer), missed

    def _command(self, p: int, action: np.ndarray, turned: np.ndarray) -> str:
        """Player p's command text for `action` (or its script's); records its last action
        and turn."""
        assert self.truth is not None
        if self.config.externals[self._team_of(p)] is not None:
            self.last_action[p], self.owed[p], turned[p] = 0.0, 0.0, 0.0
            return ""  # the external team's own program plays it
        distance = np.linalg.norm(self.truth.ball_pos - self.truth.pos[p])
        sent = player_command(
            action=action,
            script=self.scripts[p],
            messages=self.messages[p],
            mode=self.config.action_mode,
            speed=float(self.speed[p]),
            owed=float(self.owed[p]),
            kickable=bool(distance <= self.limits.kickable_distance),
            limits=self.limits,
            kick_power=self.config.kick_power,
        )
        self.last_action[p], self.owed[p], turned[p] = sent.action, sent.owed, sent.turned
        return sent.text

    def _team_of(self, p: int) -> int:
        return 0 if p < self.params.team_sizes[0] else 1

    # -- observations --------------------------------------------------------------------

    def _output(
        self, reward: np.ndarray, goals: np.ndarray, *, done: bool = False, missed: int = 0
    ) -> GameStep:
        home, away = self._observe(0), self._observe(1)
        return GameStep(
            obs=(home[0], away[0]),
            global_state=(home[1], away[1]),
            reward=reward,
            goals=goals,
            score=self.score.copy(),
            done=done,
            missed_cycles=missed,
        )

    def _observe(self, team: int) -> tuple[Observation, GlobalState]:
        assert self.truth is not None
        own = self.members[team]
        return team_observation(
            truth=self.truth,
            own=own,
            opp=self.members[1 - team],
            side=SIDES[team],
            poses=[self.localisers[p].pose for p in own],
            worlds=[self.worlds[p] for p in own],
            now=self.cycles,
            keys=self.keys,
            last_action=self.last_action,
            start=self.start,
            remaining=(self.params.episode_length - self.t) / self.params.episode_length,
            vision=self.config.vision,
            view_period=self.config.view_period,
            scales=self.scales,
        )
