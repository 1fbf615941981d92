"""Referee calls -> play modes and scoring sides, on the recorded referee sessions."""

from __future__ import annotations

import pytest

from rcss_bridge.protocol.messages import Hear
from rcss_bridge.protocol.parse import parse_message
from rcss_bridge.protocol.playmodes import PlayMode, RefereeEvent, parse_play_mode, referee_event


def events_of(transcripts, name: str) -> list[RefereeEvent]:
    events = []
    for text in transcripts.received(name):
        message = parse_message(text)
        if isinstance(message, Hear) and (event := referee_event(message)) is not None:
            events.append(event)
    return events


def test_referee_session_calls_in_order(transcripts):
    # The trainer's (ear on) log of the 2v2 probes: a kick over the touch line, over the right
    # goal line off target, over the own goal line, and into the left goal by Beta 2.
    events = events_of(transcripts, "referee_events.txt")
    assert [(e.time, e.call, e.play_mode, e.side) for e in events] == [
        (0, "kick_off_l", PlayMode.KICK_OFF_L, "l"),
        (2, "play_on", PlayMode.PLAY_ON, None),
        (6, "play_on", PlayMode.PLAY_ON, None),
        (8, "kick_in_r", PlayMode.KICK_IN_R, "r"),
        (35, "play_on", PlayMode.PLAY_ON, None),
        (39, "play_on", PlayMode.PLAY_ON, None),
        (45, "goal_kick_r", PlayMode.GOAL_KICK_R, "r"),
        (69, "play_on", PlayMode.PLAY_ON, None),
        (73, "play_on", PlayMode.PLAY_ON, None),
        (78, "corner_kick_r", PlayMode.CORNER_KICK_R, "r"),
        (103, "play_on", PlayMode.PLAY_ON, None),
        (107, "play_on", PlayMode.PLAY_ON, None),
        (114, "goal_r_1", PlayMode.GOAL_R, "r"),
        (114, "kick_off_l", PlayMode.KICK_OFF_L, "l"),
    ]
    goals = [e for e in events if e.is_goal]
    assert [(g.scoring_side, g.goals) for g in goals] == [("r", 1)]
    assert all(e.scoring_side is None for e in events if not e.is_goal)


def test_drop_ball_follows_every_untaken_set_piece(transcripts):
    calls = [e.call for e in events_of(transcripts, "referee_events_drop1.txt")]
    for set_piece in ("kick_off_l", "kick_in_r", "goal_kick_r", "corner_kick_r"):
        index = calls.index(set_piece)
        assert calls[index + 1 : index + 3] == ["drop_ball", "play_on"], set_piece
    assert calls[-4:] == ["goal_r_1", "kick_off_l", "drop_ball", "play_on"]


def test_trainer_session_goal_and_goalie_catch(transcripts):
    events = events_of(transcripts, "trainer_session.txt")
    goal = next(e for e in events if e.is_goal)
    assert (goal.time, goal.call, goal.scoring_side, goal.play_mode) == (
        62, "goal_l_1", "l", PlayMode.GOAL_L
    )  # fmt: skip
    catch = next(e for e in events if e.call == "goalie_catch_ball_r")
    after = events[events.index(catch) + 1]
    assert (catch.play_mode, catch.side) == (None, "r")
    assert (after.call, after.play_mode) == ("free_kick_r", PlayMode.FREE_KICK_R)


def test_players_hear_the_same_calls(transcripts):
    heard = [parse_message(text) for text in transcripts.received("goalie_session.txt")]
    calls = [e.call for m in heard if isinstance(m, Hear) and (e := referee_event(m))]
    assert calls == ["play_on", "goalie_catch_ball_r", "free_kick_r", "play_on", "before_kick_off"]


@pytest.mark.parametrize(
    ("call", "play_mode", "side", "goals", "unum"),
    [
        ("goal_l_12", PlayMode.GOAL_L, "l", 12, None),
        ("yellow_card_l_5", None, "l", None, 5),
        ("red_card_r_3", None, "r", None, 3),
        ("foul_r", None, "r", None, None),
        ("offside_l", PlayMode.OFFSIDE_L, "l", None, None),
        ("foul_charge_r", PlayMode.FOUL_CHARGE_R, "r", None, None),
        ("indirect_free_kick_l", PlayMode.INDIRECT_FREE_KICK_L, "l", None, None),
        ("drop_ball", PlayMode.DROP_BALL, None, None, None),
        ("half_time", None, None, None, None),
        ("time_up", None, None, None, None),
        ("penalty_winner_r", None, "r", None, None),
    ],
)
def test_calls_that_the_sessions_do_not_show(call, play_mode, side, goals, unum):
    event = referee_event(Hear(time=3, sender="referee", message=call))
    assert event == RefereeEvent(3, call, play_mode, side, goals=goals, unum=unum)


def test_only_bare_referee_calls_are_events():
    assert referee_event(Hear(19, "self", "ping", quoted=True)) is None
    assert referee_event(Hear(74, "referee", "hello", quoted=True)) is None  # the trainer's say
    assert referee_event(Hear(5, "our", None, unum=3)) is None


def test_play_mode_names_and_sides():
    assert len(PlayMode) == 51  # rcssserver PLAYMODE_STRINGS without the empty PM_Null
    assert PlayMode("kick_in_r").side == "r"
    assert PlayMode.PLAY_ON.side is None
    assert parse_play_mode("goalie_catch_ball_l") is PlayMode.FREE_KICK_L
    assert parse_play_mode("bogus_mode") is None
