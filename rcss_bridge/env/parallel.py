"""`RCSSParallelEnv`: the PettingZoo `ParallelEnv` of one game on the real RoboCup 2D server.

| property          | value                                                                   |
|-------------------|-------------------------------------------------------------------------|
| agents            | `home_0 .. home_{n-1}` (the left team, unums 1..n), `away_0 ..` (right)  |
| action space      | `hybrid`: `Box(-1, 1, (11,))`, the paper's Table 1 shape; `simple`:     |
|                   | `Box(-1, 1, (2,))` = football_env's `[move, rotate]` (`contract.actions`) |
| observation space | football_env's `Dict` (`football_env.observation`), from what each      |
|                   | player sees and its own pose estimate (`contract.observe`)              |
| reward            | football_env's: goal ±1, plus 0.1 · ball velocity towards the opponents' |
|                   | goal and 0.05 · own velocity towards the ball while shaping is on       |
| episode           | `episode_length` server cycles (400), then every agent is truncated;    |
|                   | goals restart play from a kick-off (`contract.episode`)                 |
| server            | one rcssserver of its own, started by the first `reset`, stopped by     |
|                   | `close` (`RcssBinaryNotFound` when there is none)                       |

    env = RCSSParallelEnv(RcssEnvConfig(params=EnvParams.for_team_size(2), action_mode="simple"))
    obs, infos = env.reset(seed=0)
    while env.agents:
        obs, rewards, terms, truncs, infos = env.step(
            {agent: env.action_space(agent).sample() for agent in env.agents})
    env.close()

Infos per agent: `score` (own, opponent), `goals` scored this step by (own, opponent),
`missed_cycles` (server cycles some client missed in this step), at the end `outcome` (win 1,
draw 0.5, loss 0), and `server_error` on a step the server broke off (then every agent is
truncated, a warning is logged and the next `reset` restarts the server). The critic's global
state is `global_state(team)` (a dict as football_env's `observe` gives, for the current
step) and, flattened for the home team, PettingZoo's `state()`. The server's random seed
cannot be set, so `reset(seed)` fixes only the kick-off placements.
"""

from __future__ import annotations

import logging
from typing import Any, ClassVar

import numpy as np

from football_env.observation import GlobalState
from football_env.parallel_env import TeamParallelEnv, TeamStep
from football_env.params import EnvParams
from rcss_bridge.contract.actions import action_space
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.game import GameStep, RcssGame

MISSED_CYCLES = "missed_cycles"
SERVER_ERROR = "server_error"

logger = logging.getLogger(__name__)


class RCSSParallelEnv(TeamParallelEnv):
    metadata: ClassVar[dict[str, Any]] = {"name": "rcss_football_v0", "render_modes": []}

    def __init__(self, config: RcssEnvConfig | None = None, *, team_size: int | None = None):
        if config is None:
            params = EnvParams() if team_size is None else EnvParams.for_team_size(team_size)
            config = RcssEnvConfig(params=params)
        elif team_size is not None:
            raise ValueError("give either config or team_size, not both")
        self.config = config
        self.game = RcssGame(config)
        self.render_mode = None
        self._setup(config.params, action_space(config.action_mode))
        self._last: GameStep | None = None

    @property
    def params(self) -> EnvParams:
        return self.game.params

    def _start(self, rng: np.random.Generator) -> TeamStep:
        self._last = self.game.reset(rng)
        return self._last

    def _advance(self, actions: np.ndarray) -> TeamStep:
        self._last = self.game.step(actions, self._seeds)
        if self._last.failed is not None:
            logger.warning("%s; the server restarts at the next reset", self._last.failed)
        return self._last

    def _extra_infos(self, step: TeamStep) -> dict[str, Any]:
        assert isinstance(step, GameStep)
        extra: dict[str, Any] = {MISSED_CYCLES: step.missed_cycles}
        if step.failed is not None:
            extra[SERVER_ERROR] = step.failed
        return extra

    def global_state(self, team: int) -> GlobalState:
        """`team`'s critic state now: `ball [5]`, `team [N, 10]`, `opponents [N_opp, 10]`."""
        if self._last is None:
            raise RuntimeError("global_state() called before reset()")
        return self._last.global_state[team]

    def set_shaping(self, enabled: bool) -> None:
        """Switch the shaped reward terms (and with `set_pieces="auto"` the set pieces)."""
        self.game.set_shaping(enabled)

    def render(self) -> None:
        return None

    def close(self) -> None:
        self.game.close()
        self.agents = []
