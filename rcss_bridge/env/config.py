"""`RcssEnvConfig`: everything an rcssserver game of the bridge is set up with.

`params` is football_env's `EnvParams`, read for what both simulators share: `team_sizes`
(home = the left team), `episode_length` (in server cycles), `spawn`, `spawn_noise`,
`ball_spawn`, `ball_spawn_margin`, `shaping`, `goal_reward`, `ball_reward_weight`,
`player_reward_weight`, and `max_ball_speed` / `move_speed` as football_env's speed units of
the shaped rewards. Its physics constants play no part: the server has its own.

    config = RcssEnvConfig(params=EnvParams.for_team_size(2, episode_length=200),
                           action_mode="simple")
    config = RcssEnvConfig(scripted=(None, "naive"))   # away: the rcss naive team

`scripted` names, per team (home, away), who plays that side instead of the caller's actions
(the env ignores the actions given for it): a scripted rcss team playing from its players' own
server messages (`SCRIPTS`: "naive" is `rcss_bridge.naive.NaivePlayer`), or an external
RoboCup team, `"ext=/path/to/start.sh"` (`rcss_bridge.server.external`; at most one side):

    config = RcssEnvConfig(scripted=(None, "ext=/opt/helios-base/src/start.sh"))

Where a team is named beside football_env's (evaluations, a fixed training opponent), the
scripted rcss teams go by their `RCSS_TEAMS` names (`rcss_naive`); `rcss_script` maps such a
name, or an `ext=` team, to its `scripted` entry.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Final, Literal, TypeAlias

from football_env.params import EnvParams
from rcss_bridge.contract.actions import ACTION_MODES, ActionMode
from rcss_bridge.contract.episode import SET_PIECE_OPTIONS, SetPieces
from rcss_bridge.contract.observe import VISIONS, Vision
from rcss_bridge.protocol.commands import VIEW_WIDTHS
from rcss_bridge.server.external import EXTERNAL_PREFIX, check_script, external_script
from rcss_bridge.server.process import ServerConfig

ViewWidth: TypeAlias = Literal["narrow", "normal", "wide"]
VIEW_PERIODS: dict[str, int] = {"narrow": 1, "normal": 2, "wide": 3}  # cycles between sees
TEAM_NAMES = ("home", "away")
Script: TypeAlias = str  # a SCRIPTS name or EXTERNAL_PREFIX + a start script's path
SCRIPTS: tuple[str, ...] = ("naive",)  # scripted rcss teams (`rcss_bridge.naive`)
# the scripted rcss teams by the names they go by beside football_env's: name -> SCRIPTS name
RCSS_TEAMS: Final[dict[str, Script]] = {"rcss_naive": "naive"}


def rcss_script(who: object) -> Script | None:
    """The `scripted` entry of a team the server env plays itself (an `RCSS_TEAMS` name, or an
    external team's `ext=PATH`, kept as it is), else None (a football_env team, a policy).

    >>> rcss_script("rcss_naive"), rcss_script("ext=/opt/h/start.sh"), rcss_script("naive")
    ('naive', 'ext=/opt/h/start.sh', None)
    """
    if not isinstance(who, str):
        return None
    return who if external_script(who) is not None else RCSS_TEAMS.get(who)


@dataclass(frozen=True)
class RcssEnvConfig:
    """One bridge game: the shared football_env parameters and the server's own options."""

    params: EnvParams = field(default_factory=EnvParams)
    action_mode: ActionMode = "hybrid"
    vision: Vision = "see"
    view_width: ViewWidth = "wide"  # the server's 180° cone, football_env's; a see every 3rd cycle
    set_pieces: SetPieces = "auto"  # "auto": skipped while shaping is on, played after
    kick_power: float = 100.0  # `simple` mode's kick when the ball is kickable
    goalies: bool = False  # unum 1 connects as goalie (no action catches, though)
    teams: tuple[str, str] = TEAM_NAMES  # server team names of home (left) and away (right)
    scripted: tuple[Script | None, Script | None] = (None, None)  # per team: SCRIPTS or ext=
    server: ServerConfig = field(default_factory=ServerConfig)
    step_timeout_s: float = 5.0  # per cycle; the server gives up on a client after 1.25 s
    connect_timeout_s: float = 20.0

    def __post_init__(self) -> None:
        choices: tuple[tuple[str, object, tuple[str, ...]], ...] = (
            ("action_mode", self.action_mode, ACTION_MODES),
            ("vision", self.vision, VISIONS),
            ("view_width", self.view_width, VIEW_WIDTHS),
            ("set_pieces", self.set_pieces, SET_PIECE_OPTIONS),
        )
        for name, value, allowed in choices:
            if value not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
        if len(self.scripted) != len(TEAM_NAMES):
            raise ValueError(f"scripted must be (home, away), got {self.scripted!r}")
        for team, script in zip(TEAM_NAMES, self.scripted, strict=True):
            path = external_script(script)
            if path is not None:
                check_script(path)
            elif script is not None and script not in SCRIPTS:
                raise ValueError(
                    f"scripted {team} team must be one of {SCRIPTS} or {EXTERNAL_PREFIX}PATH, "
                    f"got {script!r}"
                )
        if all(external_script(script) for script in self.scripted):
            raise ValueError("at most one side can be an external team")
        if not isinstance(self.params, EnvParams):
            raise TypeError(f"params must be an EnvParams, got {type(self.params).__name__}")

    @property
    def externals(self) -> tuple[str | None, str | None]:
        """Per team (home, away): the start script of an external team, else None."""
        home, away = (external_script(script) for script in self.scripted)
        return home, away

    @property
    def view_period(self) -> int:
        """Cycles between two sees of one player at `view_width` (server synch_see mode)."""
        return VIEW_PERIODS[self.view_width]
