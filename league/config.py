"""Config dataclasses of the opponent schemes, one per option of the `opponent` config group.

Each validates itself on construction and raises a `ValueError` naming the key and the values
it allows. `config_from_dict({"name": "league", "psi": 1.0})` builds one from a plain mapping
(as Hydra gives it) and rejects unknown names and keys.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from football_env.teams import TEAM_REGISTRY
from rcss_bridge.env.config import RCSS_TEAMS, rcss_script
from rcss_bridge.server.external import absolute, check_script, external_script


def _check_int(owner: str, key: str, value: Any, *, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{owner}.{key} must be an integer >= {low}, got {value!r}")


def _check_unit(owner: str, key: str, value: Any, *, open_low: bool = False) -> None:
    allowed = "(0, 1]" if open_low else "[0, 1]"
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or not (0.0 < value <= 1.0 if open_low else 0.0 <= value <= 1.0):
        raise ValueError(f"{owner}.{key} must be a number in {allowed}, got {value!r}")


def _check_min_games(owner: str, min_games: Any, window: int) -> None:
    _check_int(owner, "min_games", min_games, low=0)
    if min_games > window:
        raise ValueError(
            f"{owner}.min_games must be in [0, window={window}] (the window holds at most "
            f"`window` games), got {min_games!r}"
        )


@dataclass(frozen=True)
class SelfPlayConfig:
    """The opponent is always the learner's latest policy."""

    NAME: ClassVar[str] = "self_play"

    window: int = 1000  # games in the logged win rate of the latest policy against itself

    def __post_init__(self) -> None:
        _check_int("SelfPlayConfig", "window", self.window, low=1)


@dataclass(frozen=True)
class PolyakConfig:
    """A Polyak-averaged copy of the policy, frozen while the learner cannot beat it."""

    NAME: ClassVar[str] = "polyak"

    alpha: float = 0.01  # θ₂ ← α·θ₁ + (1 − α)·θ₂ after every learner step; in (0, 1]
    freeze_threshold: float = 0.55  # frozen while the learner's mean outcome is below this
    window: int = 1000  # the mean is over the last `window` games
    min_games: int = 100  # never frozen before the window holds this many games

    def __post_init__(self) -> None:
        _check_unit("PolyakConfig", "alpha", self.alpha, open_low=True)
        _check_unit("PolyakConfig", "freeze_threshold", self.freeze_threshold)
        _check_int("PolyakConfig", "window", self.window, low=1)
        _check_min_games("PolyakConfig", self.min_games, self.window)


@dataclass(frozen=True)
class LeagueConfig:
    """Past snapshots (and optional fixed members), sampled with p_i ∝ w_i^ψ."""

    NAME: ClassVar[str] = "league"

    snapshot_every: int = 10  # a snapshot joins every this many learner iterations
    psi: float = 2.0  # the exponent ψ >= 0 of p_i ∝ w_i^ψ (0: uniform)
    window: int = 1000  # w_i is over each opponent's last `window` games
    min_games: int = 100  # w_i is held at 0.5 until the window holds this many games
    max_size: int | None = None  # most snapshots kept (the oldest leaves); None: no limit
    keep_first: bool = False  # the first snapshot (the policy the run started from) never
    # leaves: it counts towards max_size, and the oldest of the others leaves instead
    include_latest: bool = False  # the latest policy is a member too (self-play games)
    handcrafted: tuple[str, ...] = ()  # `football_env.teams` names, fixed members

    def __post_init__(self) -> None:
        _check_int("LeagueConfig", "snapshot_every", self.snapshot_every, low=1)
        ok = isinstance(self.psi, int | float) and not isinstance(self.psi, bool)
        if not (ok and math.isfinite(self.psi) and self.psi >= 0.0):
            raise ValueError(f"LeagueConfig.psi must be a finite number >= 0, got {self.psi!r}")
        _check_int("LeagueConfig", "window", self.window, low=1)
        _check_min_games("LeagueConfig", self.min_games, self.window)
        if self.max_size is not None:
            _check_int("LeagueConfig", "max_size", self.max_size, low=1)
        for key in ("keep_first", "include_latest"):
            if not isinstance(getattr(self, key), bool):
                raise ValueError(
                    f"LeagueConfig.{key} must be true or false, got {getattr(self, key)!r}"
                )
        if self.keep_first and self.max_size == 1:
            raise ValueError(
                "LeagueConfig.max_size must be >= 2 with keep_first (the first snapshot and "
                "the newest), got 1"
            )
        names = tuple(self.handcrafted)
        if any(not isinstance(n, str) or not n for n in names) or len(set(names)) < len(names):
            raise ValueError(
                "LeagueConfig.handcrafted must be distinct non-empty team names "
                f"(football_env.teams.TEAM_REGISTRY), got {self.handcrafted!r}"
            )
        object.__setattr__(self, "handcrafted", names)


@dataclass(frozen=True)
class FixedConfig:
    """Every game against one handcrafted team: a `football_env.teams` name or, on the
    RoboCup server, a team the env plays there (`rcss_naive`, an external team's
    `ext=/path/to/start.sh`, `rcss_bridge.env.config.rcss_script`; the path is made
    absolute)."""

    NAME: ClassVar[str] = "fixed"

    team: str = "random"
    window: int = 1000  # games in the logged win rate of the bot against the learner

    def __post_init__(self) -> None:
        if self.team not in TEAM_REGISTRY and rcss_script(self.team) is None:
            raise ValueError(
                f"FixedConfig.team must be one of {sorted(TEAM_REGISTRY)}, or on the RoboCup "
                f"server {sorted(RCSS_TEAMS)} or ext=/path/to/start.sh, got {self.team!r}"
            )
        script = external_script(self.team)
        if script is not None:
            check_script(script)  # a one-line ValueError
            object.__setattr__(self, "team", absolute(self.team))
        _check_int("FixedConfig", "window", self.window, low=1)


SchemeConfig = SelfPlayConfig | PolyakConfig | LeagueConfig | FixedConfig
CONFIG_TYPES: dict[str, type[SchemeConfig]] = {
    SelfPlayConfig.NAME: SelfPlayConfig,
    PolyakConfig.NAME: PolyakConfig,
    LeagueConfig.NAME: LeagueConfig,
    FixedConfig.NAME: FixedConfig,
}
NAME_KEY = "name"  # the key of `config_from_dict` mappings that picks the scheme


def config_from_dict(values: Mapping[str, Any]) -> SchemeConfig:
    """The config named by `values["name"]`, with the other entries as its fields."""
    values = dict(values)
    name = values.pop(NAME_KEY, None)
    if name not in CONFIG_TYPES:
        raise ValueError(
            f"opponent scheme {NAME_KEY}={name!r} is not one of {sorted(CONFIG_TYPES)}"
        )
    config_type = CONFIG_TYPES[name]
    allowed = [field.name for field in dataclasses.fields(config_type)]
    unknown = sorted(set(values) - set(allowed))
    if unknown:
        raise ValueError(f"unknown keys {unknown} for opponent scheme {name!r}; allowed: {allowed}")
    if "handcrafted" in values:
        values["handcrafted"] = tuple(values["handcrafted"])
    return config_type(**values)
