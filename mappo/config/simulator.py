"""Which simulator a run's games are played on: football_env (the default) or the official
RoboCup 2D server through `rcss_bridge`.

    simulator = SimulatorConfig(name="rcss")                  # config key `simulator`
    env = make_vector_env(simulator, 4, params, seed=0)       # RCSSVectorEnv, 4 servers
    env = make_vector_env(FOOTBALL_ENV, 4, params, seed=0)    # SimulatorConfig(): football_env

Both implement football_env's `VectorEnv` contract (`reset`, `step`, `set_shaping`,
`snapshot`, `played`, `state_dict`, `close`, ...) with football_env's observations and
`[move, rotate]` actions, so rollout workers, evaluations and the trainer run on either
unchanged. On the server `action_mode="hybrid"` gives the paper's actions instead (Table 1:
five selectors and the powers and directions, 11 values a player); the trainer then sizes
the policy's action head from `action_size`. `params` (an `EnvParams`) holds
what the two share (team sizes, episode length, spawn, reward); on the server the physics
are the server's own. Server games cannot be saved mid-episode: a resumed run starts new
episodes there.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Final, Literal, TypeAlias

from football_env.params import EnvParams
from football_env.vector_env import VectorEnv, VectorFootballEnv
from rcss_bridge.contract.actions import ActionMode
from rcss_bridge.contract.episode import SetPieces
from rcss_bridge.contract.observe import Vision
from rcss_bridge.env.config import RcssEnvConfig, ViewWidth
from rcss_bridge.server.process import (
    SERVER_VERSION,
    RcssBinaryNotFound,
    RcssStartError,
    ServerConfig,
    find_binary,
    server_version,
)

SimulatorName: TypeAlias = Literal["football_env", "rcss"]
SIMULATORS: Final[tuple[SimulatorName, ...]] = ("football_env", "rcss")
ACTION_SIZES: Final[dict[ActionMode, int]] = {"simple": 2, "hybrid": 11}  # action_mode -> values
BOTS_PLAY_SIMPLE: Final = (
    "plays [move, rotate] actions; with simulator.action_mode=hybrid the teams are policies "
    "trained in that mode and the server's own teams (rcss_naive)"
)


@dataclass(frozen=True)
class SimulatorConfig:
    """The `simulator` config section (`SimulatorConfig()`: football_env); every field but
    `name` is for `rcss` only and is passed to `rcss_bridge.env.config.RcssEnvConfig`
    (`binary` to its `ServerConfig`), which checks them on either simulator."""

    name: SimulatorName = "football_env"
    binary: str | None = None  # rcssserver: a path or a name on PATH; None: "rcssserver"
    vision: Vision = "see"  # "see": what each player's `see` shows; "cone": football_env's rule
    view_width: ViewWidth = "wide"  # the players' view: the 180° cone, a see every 3 cycles
    set_pieces: SetPieces = "auto"  # "auto": skipped while shaping is on; "skip"; "play"
    kick_power: float = 100.0  # the kick of `[move, rotate]` actions when the ball is kickable
    step_timeout_s: float = 5.0  # how long one cycle may take before the game is given up
    action_mode: ActionMode = "simple"  # "simple": [move, rotate]; "hybrid": Table 1's 11
    # games an evaluation plays at once, one server each: more at once starve each other's
    # clients on a small machine, and a server whose clients miss 20 cycles in a row exits
    eval_servers: int = 10

    def __post_init__(self) -> None:
        if self.name not in SIMULATORS:
            raise ValueError(f"SimulatorConfig.name must be one of {SIMULATORS}, got {self.name!r}")
        if self.action_mode not in ACTION_SIZES:
            raise ValueError(
                f"SimulatorConfig.action_mode must be one of {tuple(ACTION_SIZES)}, "
                f"got {self.action_mode!r}"
            )
        if self.action_mode != "simple" and not self.on_server:
            raise ValueError(
                f"SimulatorConfig.action_mode {self.action_mode!r} is the RoboCup server's "
                "(simulator.name=rcss); football_env plays [move, rotate] actions"
            )
        if self.eval_servers < 1:
            raise ValueError(f"SimulatorConfig.eval_servers must be >= 1, got {self.eval_servers}")
        self.rcss_config(EnvParams())  # the bridge checks its own fields

    @property
    def on_server(self) -> bool:
        """Whether the games run on the RoboCup server (`name` is "rcss")."""
        return self.name == "rcss"

    def find_server(self) -> str | None:
        """The rcssserver executable `rcss` runs (None for football_env); a `ValueError`
        naming `simulator.binary` when there is none, or it does not run (its shared
        libraries not on LD_LIBRARY_PATH), before any game starts."""
        if not self.on_server:
            return None
        try:
            binary = find_binary(self.binary)
            server_version(binary)
            return binary
        except RcssStartError as error:
            raise ValueError(f"binary: {error}") from None
        except RcssBinaryNotFound:
            where = f"at {self.binary!r}" if self.binary else "on PATH"
            raise ValueError(
                f"binary: no rcssserver {where}; the rcss simulator needs rcssserver "
                f"{SERVER_VERSION} (build it from https://github.com/rcsoccersim/rcssserver), "
                "on PATH or given as simulator.binary=/path/to/rcssserver, its libraries "
                "found through LD_LIBRARY_PATH"
            ) from None

    @property
    def action_size(self) -> int:
        """Values in one player's action: 2 (`simple`) or 11 (`hybrid`)."""
        return ACTION_SIZES[self.action_mode]

    def rcss_config(self, params: EnvParams) -> RcssEnvConfig:
        """The `RcssEnvConfig` of these settings for games of `params`."""
        return RcssEnvConfig(
            params=params,
            action_mode=self.action_mode,
            vision=self.vision,
            view_width=self.view_width,
            set_pieces=self.set_pieces,
            kick_power=self.kick_power,
            server=ServerConfig(binary=self.binary),
            step_timeout_s=self.step_timeout_s,
        )


FOOTBALL_ENV: Final = SimulatorConfig()  # the default simulator of specs and evaluations


def make_vector_env(
    simulator: SimulatorConfig,
    num_games: int,
    params: EnvParams,
    *,
    seed: int = 0,
    copy: bool = False,
    scripted: tuple[str | None, str | None] = (None, None),
) -> VectorEnv:
    """`num_games` games of `params` on `simulator`.

    `scripted` names sides the server env plays itself (`RcssEnvConfig.scripted`, e.g.
    `(None, "naive")`), which needs the rcss simulator.
    """
    if scripted != (None, None) and not simulator.on_server:
        raise ValueError(
            f"scripted sides {scripted} play on the RoboCup server only: set simulator.name=rcss"
        )
    if not simulator.on_server:
        return VectorFootballEnv(num_games, params, seed=seed, copy=copy)
    from rcss_bridge.env.vector import RCSSVectorEnv

    config = dataclasses.replace(simulator.rcss_config(params), scripted=scripted)
    return RCSSVectorEnv(num_games, seed=seed, config=config, copy=copy)
