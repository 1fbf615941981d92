"""`RcssGame`: one game on its own rcssserver, in the arrays of football_env's contract.

    game = RcssGame(RcssEnvConfig(params=EnvParams.for_team_size(2)))
    out = game.reset(rng)                       # starts the server on the first call
    while not out.done:
        out = game.step(actions, rng)           # [P, A]: home players, then away
    game.close()

Players are home (the left team, unums 1..N) then away; one `step` is one server cycle.
What happens in a step, in order:

1. each player's action becomes one body command; the trainer sends what the previous cycle
   left to do (putting the ball back in play after a set piece)
2. the server runs the cycle; the trainer's `see_global` is the true state, and each
   player's messages feed its own estimates (`GamePlayers`)
3. rewards from the true state and the referee's goal calls; after a goal the trainer sets up
   a kick-off in one more cycle (players idle), so the step returns the kick-off, as
   football_env does
4. the observations of both teams and the critic's global states

`step` is `send` then `receive`: `RCSSVectorEnv` sends every game's commands before it waits
for any, so the servers run their cycles at the same time.

A scripted side (`RcssEnvConfig.scripted`) is played by `NaivePlayer`s: its rows of
`actions` are ignored. An external team (`"ext=/path/to/start.sh"`, `ExternalTeam`) runs as
its own program against this server, which the trainer places at kick-offs like any others;
the env sees it only in the true state, and its `played` rows are zero.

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
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.players import GamePlayers
from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import SeeGlobal, latest
from rcss_bridge.protocol.playmodes import PlayMode
from rcss_bridge.server.clients import RcssMissedCycle, RcssTimeout, SyncClients
from rcss_bridge.server.endpoint import ClientEndpoint
from rcss_bridge.server.external import ExternalTeam
from rcss_bridge.server.process import RcssError, RcssServer, summary

logger = logging.getLogger(__name__)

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
    failed: str | None = None  # why the server broke off the episode, in one line
    missed_cycles: int = 0  # server cycles that ran without all commands in this step


class RcssGame:
    """One game: its server, the clients and each player's estimate of where it is."""

    def __init__(self, config: RcssEnvConfig | None = None) -> None:
        self.config = config or RcssEnvConfig()
        self.params = self.config.params
        self.server = RcssServer(self.config.server)  # RcssBinaryNotFound without a binary
        self.clients: SyncClients | None = None
        self.players = GamePlayers(self.config)
        self.n_players, self.members = self.players.n_players, self.players.members
        self.keys, self.ours = self.players.keys, self.players.ours
        self.scales = Scales()
        self.limits = A.ActionLimits()
        self.guest: ExternalTeam | None = None  # an external team's program, if one plays
        for team, script in enumerate(self.config.externals):
            if script is not None:
                size = self.params.team_sizes[team]
                self.guest = ExternalTeam(script, name=self.config.teams[team], size=size)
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
        commanded = [
            self.players.command(p, actions[p], truth=self.truth, limits=self.limits)
            for p in range(self.n_players)
        ]
        texts = [text for text, _ in commanded]
        turned = np.array([turn for _, turn in commanded])
        self.players.played = self.players.last_action.copy()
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
        self.players.turns[:] = 0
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
        # whoever steps the game warns in one line (`GameStep.failed`); the whole error,
        # with a dead server's last output, is here
        logger.debug("rcss game: %s: %s", type(error).__name__, error)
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
            failed=summary(error),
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
        self.players.place(placement)
        _, missed = self._cycle([idle] * self.n_players, trainer, np.zeros(self.n_players))
        self._started = True
        self._pending = []
        self.mode = PlayMode.PLAY_ON  # reset_commands end in it
        return missed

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
        self.players.take_in(cycle.players, ours=self.ours, turned=turned, cycle=self.cycles)
        return referee_calls(cycle.trainer), missed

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
        return self.players.observe(
            team,
            truth=self.truth,
            keys=self.keys,
            scales=self.scales,
            now=self.cycles,
            remaining=(self.params.episode_length - self.t) / self.params.episode_length,
        )
