"""Referee play modes and calls of rcssserver 19, and what a heard call means.

The referee announces every play-mode change as `(hear T referee MODE)` to players and as
`(hear referee T MODE)` to the trainer, plus a few calls that are not modes. In
`RefereeEvent.side` a call names one side:

| calls                                                         | the named side ...         |
|---------------------------------------------------------------|----------------------------|
| `kick_off_l`, `kick_in_r`, `free_kick_l`, `corner_kick_r`,    | takes the restart          |
| `goal_kick_l`, `indirect_free_kick_r`, `penalty_kick_l`       |                            |
| `goal_l_3` (mode `goal_l`, `goals` = 3)                       | scored (its 3rd goal)      |
| `offside_l`, `foul_charge_l`, `foul_push_l`, `back_pass_l`,   | offended                   |
| `free_kick_fault_l`, `catch_fault_l`, `illegal_defense_l`     |                            |
| `foul_l` (no mode; a free kick call follows)                  | fouled                     |
| `goalie_catch_ball_r` (no mode; `free_kick_r` follows)        | its goalie caught the ball |
| `yellow_card_l_5`, `red_card_r_3` (no mode; `unum` = 5, 3)    | has the carded player      |

`drop_ball`, `play_on`, `before_kick_off`, `time_over`, ... change the mode and name no side;
`half_time`, `time_up`, `time_extended`, `penalty_winner_l`, `penalty_draw` are announcements.
Server time does not advance during stoppages (before_kick_off, after goals, offsides, ...),
so the `T` of consecutive calls can repeat.
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass
from typing import Literal, Protocol


class Heard(Protocol):
    """What `referee_event` reads of a `messages.Hear` (playmodes sits below messages)."""

    @property
    def time(self) -> int: ...

    @property
    def sender(self) -> str: ...

    @property
    def message(self) -> str | None: ...

    @property
    def quoted(self) -> bool: ...


REFEREE = "referee"


class PlayMode(str, enum.Enum):
    """The server's play modes, valued by their protocol names (rcssserver `PLAYMODE_STRINGS`)."""

    BEFORE_KICK_OFF = "before_kick_off"
    TIME_OVER = "time_over"
    PLAY_ON = "play_on"
    KICK_OFF_L = "kick_off_l"
    KICK_OFF_R = "kick_off_r"
    KICK_IN_L = "kick_in_l"
    KICK_IN_R = "kick_in_r"
    FREE_KICK_L = "free_kick_l"
    FREE_KICK_R = "free_kick_r"
    CORNER_KICK_L = "corner_kick_l"
    CORNER_KICK_R = "corner_kick_r"
    GOAL_KICK_L = "goal_kick_l"
    GOAL_KICK_R = "goal_kick_r"
    GOAL_L = "goal_l"
    GOAL_R = "goal_r"
    DROP_BALL = "drop_ball"
    OFFSIDE_L = "offside_l"
    OFFSIDE_R = "offside_r"
    PENALTY_KICK_L = "penalty_kick_l"
    PENALTY_KICK_R = "penalty_kick_r"
    FIRST_HALF_OVER = "first_half_over"
    PAUSE = "pause"
    HUMAN_JUDGE = "human_judge"
    FOUL_CHARGE_L = "foul_charge_l"
    FOUL_CHARGE_R = "foul_charge_r"
    FOUL_PUSH_L = "foul_push_l"
    FOUL_PUSH_R = "foul_push_r"
    FOUL_MULTIPLE_ATTACK_L = "foul_multiple_attack_l"
    FOUL_MULTIPLE_ATTACK_R = "foul_multiple_attack_r"
    FOUL_BALLOUT_L = "foul_ballout_l"
    FOUL_BALLOUT_R = "foul_ballout_r"
    BACK_PASS_L = "back_pass_l"
    BACK_PASS_R = "back_pass_r"
    FREE_KICK_FAULT_L = "free_kick_fault_l"
    FREE_KICK_FAULT_R = "free_kick_fault_r"
    CATCH_FAULT_L = "catch_fault_l"
    CATCH_FAULT_R = "catch_fault_r"
    INDIRECT_FREE_KICK_L = "indirect_free_kick_l"
    INDIRECT_FREE_KICK_R = "indirect_free_kick_r"
    PENALTY_SETUP_L = "penalty_setup_l"
    PENALTY_SETUP_R = "penalty_setup_r"
    PENALTY_READY_L = "penalty_ready_l"
    PENALTY_READY_R = "penalty_ready_r"
    PENALTY_TAKEN_L = "penalty_taken_l"
    PENALTY_TAKEN_R = "penalty_taken_r"
    PENALTY_MISS_L = "penalty_miss_l"
    PENALTY_MISS_R = "penalty_miss_r"
    PENALTY_SCORE_L = "penalty_score_l"
    PENALTY_SCORE_R = "penalty_score_r"
    ILLEGAL_DEFENSE_L = "illegal_defense_l"
    ILLEGAL_DEFENSE_R = "illegal_defense_r"

    @property
    def side(self) -> Literal["l", "r"] | None:
        """The side named by the mode (`kick_in_r` -> "r"), None for neutral modes."""
        return _side_suffix(self.value)


# fullstate reports a free kick after a goalie catch under this name instead of free_kick_*.
GOALIE_CATCH_MODES = {
    "goalie_catch_ball_l": PlayMode.FREE_KICK_L,
    "goalie_catch_ball_r": PlayMode.FREE_KICK_R,
}

_GOAL_CALL = re.compile(r"goal_([lr])_([0-9]{1,9})")
_CARD_CALL = re.compile(r"(yellow|red)_card_([lr])_([0-9]{1,9})")
_SIDE_CALL = re.compile(
    r"(?:foul|goalie_catch_ball|penalty_onfield|penalty_foul|penalty_winner)_([lr])"
)


def parse_play_mode(name: str) -> PlayMode | None:
    """The play mode called `name` (including fullstate's `goalie_catch_ball_x`), else None."""
    try:
        return PlayMode(name)
    except ValueError:
        return GOALIE_CATCH_MODES.get(name)


@dataclass(frozen=True)
class RefereeEvent:
    """What a referee call means: the new play mode (if any) and the side it names.

    `goals` is the scoring team's goal count for a goal call, `unum` the carded player.
    """

    time: int
    call: str
    play_mode: PlayMode | None
    side: Literal["l", "r"] | None
    goals: int | None = None
    unum: int | None = None

    @property
    def is_goal(self) -> bool:
        return self.goals is not None

    @property
    def scoring_side(self) -> Literal["l", "r"] | None:
        """The side that scored, for a goal call; None otherwise."""
        return self.side if self.goals is not None else None


def referee_event(hear: Heard) -> RefereeEvent | None:
    """The referee call in `hear`, or None if it is not one (players, coaches, trainer's say).

    >>> from rcss_bridge.protocol.messages import Hear
    >>> referee_event(Hear(time=62, sender="referee", message="goal_l_1")).scoring_side
    'l'
    """
    if hear.sender != REFEREE or hear.quoted or hear.message is None:
        return None
    call = hear.message
    mode = parse_play_mode(call)
    if mode is not None and call not in GOALIE_CATCH_MODES:
        return RefereeEvent(time=hear.time, call=call, play_mode=mode, side=mode.side)
    goal = _GOAL_CALL.fullmatch(call)
    if goal is not None:
        side = _as_side(goal.group(1))
        scored = PlayMode.GOAL_L if side == "l" else PlayMode.GOAL_R
        return RefereeEvent(hear.time, call, scored, side, goals=int(goal.group(2)))
    card = _CARD_CALL.fullmatch(call)
    if card is not None:
        return RefereeEvent(hear.time, call, None, _as_side(card.group(2)), unum=int(card.group(3)))
    named = _SIDE_CALL.fullmatch(call)
    named_side = _as_side(named.group(1)) if named is not None else None
    return RefereeEvent(time=hear.time, call=call, play_mode=None, side=named_side)


def _side_suffix(name: str) -> Literal["l", "r"] | None:
    if name.endswith("_l"):
        return "l"
    if name.endswith("_r"):
        return "r"
    return None


def _as_side(letter: str) -> Literal["l", "r"]:
    return "l" if letter == "l" else "r"
