"""`RCSSVectorEnv`: B rcssserver games behind `VectorFootballEnv`'s surface, so rollout
workers and evaluations run on the real server with football_env policies and bots.

    env = RCSSVectorEnv(4, EnvParams.for_team_size(2), seed=0)   # 4 servers, simple mode
    out = env.reset()
    while True:
        out = env.step(home_actions, away_actions)                 # [4, 2, 2] each
        out.reward[HOME], out.done, out.final_score[out.done]
    env.close()

One server per game, each started by the first `reset` (a few seconds each) and stopped by
`close`; a step sends every game's commands, then waits for each game's cycle, so the servers
run their cycles at the same time. Actions
are football_env's `[move, rotate]` (`action_mode="simple"`, the default) or the paper's 11
hybrid values (`action_mode="hybrid"`: five selectors, then powers and directions;
`rcss_bridge.contract.actions`), `[B, N_team, action_space.shape[0]]` per team. `params`
(an `EnvParams`) is what the games share with football_env (`rcss_bridge.env.config`), so
`env.params.episode_length` and `env.params.team_sizes` mean what they mean there. Finished
games restart inside `step` (one kick-off cycle): where `out.done` is set, `out.obs` shows
the new episode and `out.final_score` the one that ended. A game whose server broke off is
done too (its `final_score` the score so far) and `truncated` (cut short: learners must not
take its end for a real one); its server restarts at once, `failures` counts these and a
warning is logged. A server that fails while its game resets is replaced the same way (up to
`RESET_ATTEMPTS` times in a row, then an `RcssError`).

`state` is the true state of every game (the trainer's see_global) as football_env's
`EnvState`, on football_env's pitch (`football_frame`), and `played` what every player did in
the last step as `[move, rotate]`: with them evaluations reduce the same per-step team metrics
and heatmaps as on football_env. A side that `config.scripted` names (`"naive"`: the rcss
naive team) plays from its own server messages; the actions given for it are ignored.

Unlike football_env, games in progress cannot be saved: `state_dict` keeps the seed and the
shaping switch, and `load_state_dict` starts fresh episodes from them.

A server in synchronous mode exits after 20 cycles in a row that waited 1.25 s for a client,
so an env that is not stepped for 25 s (a long learner update, an evaluation, a checkpoint)
would lose every game. `park()` says that is coming: a thread answers every server's cycles
(`RcssGame.park`, `KEEP_ALIVE_S`) until the next `step` or `reset`, which first puts every
game back as it was. Rollout workers park their env after each fragment.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from football_env.core import non_finite_error
from football_env.params import AWAY, HOME, TEAM_NAMES, EnvParams
from football_env.state import EnvState, make_state
from football_env.vector_env import BatchedEnv, VecStep
from rcss_bridge.contract.actions import action_space
from rcss_bridge.contract.frames import Scales, canonical_xy
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.game import FAILURES, GameStep, RcssGame
from rcss_bridge.server.process import RcssError, summary

logger = logging.getLogger(__name__)

KEEP_ALIVE_S = 0.2  # while parked, how often every server's waiting cycle is answered
RESET_ATTEMPTS = 3  # a game whose server fails while it resets gets this many fresh servers


class RCSSVectorEnv(BatchedEnv):
    """`num_games` rcssserver games stepped together, arrays shaped `[B, N_team, ...]`."""

    def __init__(
        self,
        num_games: int,
        params: EnvParams | None = None,
        *,
        seed: int = 0,
        config: RcssEnvConfig | None = None,
        copy: bool = True,
    ) -> None:
        """`params` replaces `config.params`; `copy` is VectorFootballEnv's (every step's
        arrays are fresh here anyway)."""
        if num_games < 1:
            raise ValueError(f"num_games must be >= 1, got {num_games}")
        config = config or RcssEnvConfig(action_mode="simple")
        if params is not None:
            config = dataclasses.replace(config, params=params)
        self.config = config
        self.params = config.params
        self.num_games = num_games
        self.failures = 0  # episodes the server broke off
        self.missed_cycles = 0  # cycles a server ran without some commands (GameStep's)
        self._seed = seed
        self._rngs = self._generators(seed)
        self.games = [RcssGame(config) for _ in range(num_games)]
        self._keeper: threading.Thread | None = None
        self._unparked = threading.Event()

    def _generators(self, seed: int) -> list[np.random.Generator]:
        """One kick-off generator per game, independent streams of `seed`."""
        children = np.random.SeedSequence(seed).spawn(self.num_games)
        return [np.random.default_rng(child) for child in children]

    def set_shaping(self, enabled: bool) -> None:
        """Switch the shaped reward terms (and with `set_pieces="auto"` the set pieces)."""
        super().set_shaping(enabled)
        for game in self.games:
            game.set_shaping(enabled)

    def park(self) -> None:
        """No step for a while: keep every server's cycles going until the next step or
        reset (a thread answers them every `KEEP_ALIVE_S`)."""
        if self._keeper is not None:
            return
        for game in self.games:
            game.park()
        self._unparked.clear()
        self._keeper = threading.Thread(target=self._keep_alive, name="rcss-keep-alive")
        self._keeper.daemon = True
        self._keeper.start()

    def _keep_alive(self) -> None:
        while not self._unparked.wait(KEEP_ALIVE_S):
            for game in self.games:
                game.keep_alive()

    def _unpark(self) -> None:
        if self._keeper is None:
            return
        self._unparked.set()
        self._keeper.join()
        self._keeper = None
        for game in self.games:
            game.unpark()

    def reset(self, seed: int | None = None) -> VecStep:
        """Fresh episodes in every game (kick-offs drawn from `seed`, else the next seed)."""
        self._unpark()
        self._seed = self._seed + 1 if seed is None else seed
        self._rngs = self._generators(self._seed)
        outs = [self._reset(g, rng) for g, rng in enumerate(self._rngs)]
        zeros = np.zeros((self.num_games, 2), dtype=np.int64)
        return self._stack(outs, np.zeros(self.num_games, dtype=bool), zeros, zeros.copy())

    def snapshot(self) -> EnvState:
        """The true state of every game now (`state`, already a fresh copy)."""
        return self.state

    @property
    def action_space(self) -> spaces.Box:
        """One player's action: `[move, rotate]`, or the 11 values of `hybrid` mode."""
        return action_space(self.config.action_mode)

    def step(self, home_actions: np.ndarray, away_actions: np.ndarray) -> VecStep:
        """Step every game with `[B, N_team, A]` actions per team (A: `action_space`)."""
        b, size = self.num_games, self.action_space.shape[0]
        n_home, n_away = self.team_sizes
        home = _checked(home_actions, (b, n_home, size), TEAM_NAMES[HOME])
        away = _checked(away_actions, (b, n_away, size), TEAM_NAMES[AWAY])
        self._unpark()
        outs, rewards, goals = [], [], np.zeros((b, 2), dtype=np.int64)
        done = np.zeros(b, dtype=bool)
        truncated = np.zeros(b, dtype=bool)
        final_score = np.zeros((b, 2), dtype=np.int64)
        for g, game in enumerate(self.games):  # every server runs its cycle meanwhile
            game.send(np.concatenate([home[g], away[g]]))
        for g, (game, rng) in enumerate(zip(self.games, self._rngs, strict=True)):
            out = game.receive(rng)
            rewards.append(out.reward)
            self.missed_cycles += out.missed_cycles
            goals[g], final_score[g], done[g] = out.goals, out.score, out.done
            if out.failed is not None:
                truncated[g] = True
                self.failures += 1
                logger.warning("game %d: %s; its server restarts", g, out.failed)
            if out.done:
                out = self._reset(g, rng)
            outs.append(out)
        return self._stack(outs, done, goals, final_score, np.stack(rewards), truncated)

    def _reset(self, g: int, rng: np.random.Generator) -> GameStep:
        """A fresh episode of game `g`. A server that fails meanwhile (it died during the
        kick-off cycle, say) is counted in `failures` and replaced (`RcssGame.reset` drops
        its clients before it raises, so the next reset starts a fresh server), up to
        `RESET_ATTEMPTS` times; then the last failure is raised as an `RcssError`."""
        for attempt in range(1, RESET_ATTEMPTS + 1):
            try:
                return self.games[g].reset(rng)
            except FAILURES as error:
                self.failures += 1
                failure = summary(error)
                if attempt == RESET_ATTEMPTS:
                    raise RcssError(
                        f"game {g}: its server failed {RESET_ATTEMPTS} resets in a row "
                        f"(the last: {failure})"
                    ) from error
                logger.warning("game %d: %s while it reset; its server restarts", g, failure)
        raise AssertionError("unreachable")

    @property
    def state(self) -> EnvState:
        """The true state of every game now, in football_env's world frame (home attacks
        +x, y up) and on its pitch (`football_frame`): `pos`, `start_pos` [B, P, 2], `heading`
        [B, P] radians, `vel` [B, P, 2] the last cycle's displacement, `ball_pos`, `ball_vel`
        [B, 2], `last_action` [B, P, 2], `score` [B, 2], `t` [B]. A fresh copy each time."""
        games = self.games
        truths = [game.truth for game in games]
        if None in truths:
            raise RuntimeError("state before reset()")

        def frame(points: list[np.ndarray]) -> np.ndarray:  # [B, ..., 2]
            return np.stack([football_frame(xy=xy, scales=game.scales, params=self.params)
                             for xy, game in zip(points, games, strict=True)])  # fmt: skip

        known = [truth for truth in truths if truth is not None]
        return make_state(
            self.params,
            pos=frame([truth.pos for truth in known]),
            heading=np.stack([-np.radians(truth.body) for truth in known]),
            vel=frame([t.vel / g.scales.player_decay for t, g in zip(known, games, strict=True)]),
            ball_pos=frame([truth.ball_pos for truth in known]),
            ball_vel=frame([truth.ball_vel for truth in known]),
            start_pos=frame([game.players.start for game in games]),
            last_action=np.stack([game.players.last_action for game in games]),
            score=np.stack([game.score for game in games]),
            t=np.array([game.t for game in games]),
            seed=self._seed,
        )

    @property
    def played(self) -> tuple[np.ndarray, np.ndarray]:
        """What every player did in the last step as `[move, rotate]` (the equivalents of the
        commands sent, `rcss_bridge.contract.actions.equivalent_action`, for scripted sides):
        (home [B, N_home, 2], away [B, N_away, 2])."""
        played = np.stack([game.players.played for game in self.games])  # [B, P, 2]
        n_home = self.team_sizes[HOME]
        return played[:, :n_home], played[:, n_home:]

    def state_dict(self) -> dict[str, Any]:
        """The next seed in line and the shaping switch (games in progress are not kept)."""
        return {"seed": self._seed, "shaping": self.params.shaping}

    def load_state_dict(self, saved: Mapping[str, Any]) -> VecStep:
        """Fresh episodes from a `state_dict`'s seed and shaping switch."""
        self.set_shaping(bool(saved["shaping"]))
        return self.reset(seed=int(saved["seed"]))

    def close(self) -> None:
        self._unparked.set()
        if self._keeper is not None:
            self._keeper.join()
            self._keeper = None
        for game in self.games:
            game.close()

    def _stack(
        self,
        outs: list[GameStep],
        done: np.ndarray,
        goals: np.ndarray,
        final_score: np.ndarray,
        rewards: np.ndarray | None = None,
        truncated: np.ndarray | None = None,
    ) -> VecStep:
        n_home = self.team_sizes[0]
        if rewards is None:
            rewards = np.zeros((self.num_games, sum(self.team_sizes)), dtype=np.float32)
        obs = tuple({k: np.stack([o.obs[t][k] for o in outs]) for k in outs[0].obs[t]}
                    for t in (HOME, AWAY))  # fmt: skip
        glob = tuple(
            {k: np.stack([o.global_state[t][k] for o in outs]) for k in outs[0].global_state[t]}
            for t in (HOME, AWAY)
        )
        return VecStep(
            obs=(obs[HOME], obs[AWAY]),
            global_state=(glob[HOME], glob[AWAY]),
            reward=(rewards[:, :n_home], rewards[:, n_home:]),
            done=done,
            truncated=np.zeros_like(done) if truncated is None else truncated,
            goals=goals,
            score=np.stack([o.score for o in outs]),
            final_score=final_score,
        )


def _checked(actions: np.ndarray, shape: tuple[int, ...], team: str) -> np.ndarray:
    """`actions` as float64 of `shape`, all finite: checked for the whole batch before any
    game is stepped (as football_env does), so a bad value changes nothing."""
    array = np.asarray(actions, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(
            f"{team} actions must have shape {shape} ([move, rotate]), got {array.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise non_finite_error(int(bad[0]), shape, f"{team} actions")
    return array


def football_frame(*, xy: np.ndarray, scales: Scales, params: EnvParams) -> np.ndarray:
    """Server points or vectors `[..., 2]` in football_env's world frame (the home team's
    canonical frame: y up) on its pitch: x · 50 / 52.5, y · 35 / 34 for the default sizes.

    >>> football_frame(xy=np.array([52.5, -17.0]), scales=Scales(), params=EnvParams()).tolist()
    [50.0, 17.5]
    """
    pitch = np.array([params.half_length, params.half_width])
    return scales.position(canonical_xy(np.asarray(xy, dtype=np.float64), "l")) * pitch
