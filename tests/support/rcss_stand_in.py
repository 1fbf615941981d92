"""A stand-in for `rcss_bridge.env.game.RcssGame` (one server game): the same surface over
one football_env game, so what sits above a game (`RCSSParallelEnv`, `RCSSVectorEnv`, the
trainer on the `rcss` simulator) is tested without a server. Patch it in where `RcssGame` is
looked up (`rcss_bridge.env.parallel`, `rcss_bridge.env.vector`)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from football_env.params import AWAY, HOME
from football_env.vector_env import VecStep, VectorFootballEnv
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.game import GameStep


class StandInGame:
    """`RcssGame`'s surface over one football_env game; `fail_at`: the step at which the
    "server" breaks off the episode, as a dead rcssserver does. In `hybrid` mode the game
    moves each player by its dash power (index 5) and turns it by its turn moment (10)."""

    fail_at: int | None = None
    received: ClassVar[list[tuple[int, ...]]] = []  # the shape of every step's actions
    events: ClassVar[list[tuple[str, int]]] = []  # ("send" | "receive" | "park" |
    # "keep_alive" | "unpark", id(game)) in order

    def __init__(self, config: RcssEnvConfig) -> None:
        self.params = config.params
        self.hybrid = config.action_mode == "hybrid"
        self.env = VectorFootballEnv(1, config.params)
        self.t = 0
        self.sent: np.ndarray | None = None
        self.closed = False

    def reset(self, rng: np.random.Generator) -> GameStep:
        self.t = 0
        out = self.env.reset(seed=int(rng.integers(2**31)))
        return self._step(out, done=False, failed=None)

    def step(self, actions: np.ndarray, rng: np.random.Generator) -> GameStep:
        self.send(actions)
        return self.receive(rng)

    def send(self, actions: np.ndarray) -> None:
        StandInGame.events.append(("send", id(self)))
        self.sent = actions

    def receive(self, rng: np.random.Generator) -> GameStep:
        StandInGame.events.append(("receive", id(self)))
        actions, self.sent = self.sent, None
        assert actions is not None, "receive() without send()"
        self.t += 1
        StandInGame.received.append(actions.shape)
        if self.hybrid:  # [P, 11] -> [move, rotate]: the dash power and the turn moment
            actions = actions[:, [5, 10]]
        n_home = self.params.team_sizes[HOME]
        out = self.env.step(actions[None, :n_home], actions[None, n_home:])
        failed = "RcssServerDied: the server exited" if self.t == self.fail_at else None
        return self._step(out, done=bool(out.done[0]) or failed is not None, failed=failed)

    def _step(self, out: VecStep, *, done: bool, failed: str | None) -> GameStep:
        team = (HOME, AWAY)
        return GameStep(
            obs=tuple({k: v[0] for k, v in out.obs[t].items()} for t in team),  # type: ignore[arg-type]
            global_state=tuple({k: v[0] for k, v in out.global_state[t].items()} for t in team),  # type: ignore[arg-type]
            reward=np.concatenate([out.reward[HOME][0], out.reward[AWAY][0]]),
            goals=out.goals[0],
            score=out.final_score[0] if done else out.score[0],
            done=done,
            failed=failed,
            missed_cycles=1 if self.t == 3 else 0,
        )

    def park(self) -> None:
        StandInGame.events.append(("park", id(self)))

    def keep_alive(self) -> None:
        StandInGame.events.append(("keep_alive", id(self)))

    def unpark(self) -> None:
        StandInGame.events.append(("unpark", id(self)))

    def set_shaping(self, enabled: bool) -> None:
        self.env.set_shaping(enabled)

    def close(self) -> None:
        self.closed = True
