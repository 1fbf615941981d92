"""parse_message on message forms the grammar allows but the transcripts do not show, and on
malformed messages (which must raise ProtocolError and nothing else)."""

from __future__ import annotations

import logging

import pytest

from rcss_bridge.protocol.messages import (
    Clang,
    ErrorMessage,
    FullState,
    Hear,
    Ok,
    See,
    SeenPlayer,
    SenseBody,
    UnknownMessage,
)
from rcss_bridge.protocol.parse import parse_message
from rcss_bridge.protocol.playmodes import PlayMode
from rcss_bridge.protocol.sexp import CLIP_CHARS, ProtocolError


def seen_player(obj: str) -> SeenPlayer:
    see = parse_message(f"(see 7 {obj})")
    assert isinstance(see, See)
    (player,) = see.players
    return player


@pytest.mark.parametrize(
    ("obj", "fields"),
    [
        ("((p) 50 10)", dict(team=None, unum=None, distance=50.0, direction=10.0)),
        ('((p "Beta" 9) 20.1 -3 95)', dict(unum=9, point_dir=95.0, body_dir=None)),
        ('((p "Beta" 9) 9 -3 0.1 -0.2)', dict(dist_change=0.1, dir_change=-0.2, body_dir=None)),
        (
            '((p "Beta" 9) 9 -3 0 0 40 10 -60 t)',
            dict(body_dir=40.0, head_dir=10.0, point_dir=-60.0, tackling=True),
        ),
        ('((p "Beta" 9) 9 -3 0 0 40 10 k y)', dict(kicking=True, card="yellow", fouled=False)),
        ('((p "Beta" 9) 9 -3 0 0 40 10 f r)', dict(fouled=True, card="red")),
        ('((p "our team" 1 goalie) 3 0)', dict(team="our team", goalie=True)),
    ],
)
def test_seen_player_forms(obj, fields):
    player = seen_player(obj)
    for name, value in fields.items():
        assert getattr(player, name) == value, name


def test_unnamed_close_landmarks():
    see = parse_message("(see 3 ((F) 2.5 -170) ((G) 1.9 175) ((f g r b) 8 30))")
    assert isinstance(see, See)
    assert [(lm.name, lm.is_goal) for lm in see.landmarks] == [
        (None, False),
        (None, True),
        ("f g r b", False),
    ]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('(hear 5 -30 our 3 "pass")', Hear(5, "our", "pass", True, direction=-30.0, unum=3)),
        ('(hear 5 12.5 opp "x")', Hear(5, "opp", "x", True, direction=12.5)),
        ('(hear 5 12 "old style")', Hear(5, "player", "old style", True, direction=12.0)),
        ("(hear 5 our 3)", Hear(5, "our", None, unum=3)),
        ("(hear 5 opp)", Hear(5, "opp", None)),
        ('(hear 5 online_coach_left "go")', Hear(5, "online_coach_left", "go", True)),
        (
            "(hear 5 online_coach_right (info (6000 (true) (do our {2} (home (pt 0 0))))))",
            Hear(5, "online_coach_right", "(info (6000 (true) (do our {2} (home (pt 0 0)))))"),
        ),
        ("(hear 300 referee time_up)", Hear(300, "referee", "time_up")),
    ],
)
def test_hear_forms(text, expected):
    assert parse_message(text) == expected


def test_sense_body_cards_collisions_and_missing_items():
    body = parse_message(
        "(sense_body 9 (view_mode low wide) (stamina 100.5 0.6 0) (speed 1 2) "
        "(collision (player) (post)) (foul (charged 3) (card yellow)) (future_item 1 2))"
    )
    assert isinstance(body, SenseBody)
    assert (body.view_quality, body.view_width, body.stamina_capacity) == ("low", "wide", 0.0)
    assert (body.collisions, body.foul_charged, body.card) == (("player", "post"), 3, "yellow")
    assert (body.head_angle, body.arm, body.focus_point) == (0.0, None, None)


def test_fullstate_pointing_player_with_card():
    state = parse_message(
        "(fullstate 4 (pmode goalie_catch_ball_r) (vmode high narrow) (score 2 1) "
        "((b) 1 2 0.5 0) ((p r 7 3) 1 2 0 0 90 -10 12.5 45 (focus_point 3 20) "
        "(stamina 7000 0.9 1 120000) k y))"
    )
    assert isinstance(state, FullState)
    assert state.play_mode is PlayMode.FREE_KICK_R  # the name fullstate uses after a catch
    assert (state.counts, state.arm, state.score_own, state.score_opp) == ((), None, 2, 1)
    (player,) = state.players
    assert (player.side, player.unum, player.player_type, player.goalie) == ("r", 7, 3, False)
    assert (player.point_dist, player.point_dir, player.focus_dist, player.focus_dir) == (
        12.5, 45.0, 3.0, 20.0
    )  # fmt: skip
    assert (player.kicking, player.card) == (True, "yellow")


def test_other_replies():
    assert parse_message("(clang (ver 7 8))") == Clang(name=None, min_version=7, max_version=8)
    assert parse_message("(clang (ver Alpha 7 8))") == Clang("Alpha", 7, 8)
    assert parse_message("(ok clang (ver 7 8))") == Ok("clang", ("(ver 7 8)",))
    assert parse_message("(error no team with name Gamma)") == ErrorMessage(
        "no team with name Gamma"
    )


def test_bytes_with_the_servers_trailing_nul():
    assert parse_message(b"(hear 0 referee play_on)\x00") == Hear(0, "referee", "play_on")
    with pytest.raises(ProtocolError, match="UTF-8"):
        parse_message(b"(hear 0 referee \xff)\x00")


def test_unknown_message_is_returned_and_logged_at_debug(caplog):
    with caplog.at_level(logging.DEBUG, logger="rcss_bridge.protocol.parse"):
        message = parse_message("(monitor_only 1 2 (x))")
    assert message == UnknownMessage(head="monitor_only", text="(monitor_only 1 2 (x))")
    assert any("monitor_only" in record.getMessage() for record in caplog.records)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("(see 2 ((f c) 42.5))", "expected ((NAME) VALUES...)"),
        ("(see 2 ((f c) 42.5 -11 0))", "DIST DIR [DIST_CHG DIR_CHG]"),
        ('(see 2 ((p "A" 1) 1 2 3 4 5))', "2, 3, 4, 6 or 7 numbers, got 5"),
        ('(see 2 ((p "A" 1) 1 2 x))', "unknown player flag x"),
        ("(see 2 ((b) 1 2) ((b) 1 2))", "two balls"),
        ("(see 2 ((P A) 1 2))", "(P) carries no name"),
        ("(see 2 ((z) 1 2))", "unknown see object"),
        ("(see two)", "expected an integer"),
        ("(sense_body 1 (stamina 1 2))", "without (view_mode"),
        ("(sense_body 1 (view_mode high) (stamina 1 2) (speed 0))", "(view_mode QUALITY WIDTH)"),
        ("(hear 1)", "(hear TIME SENDER"),
        ("(hear 1 referee)", "hear without a message"),
        ("(init l 2 kick_off_x)", "unknown play mode"),
        ("(init x 2 play_on)", "expected side"),
        ("(fullstate 1 (pmode play_on) (vmode high normal) (score 0 0))", "without the ball"),
        ("(player_type (speed 1))", "(id N)"),
        ("(server_param (a (b)))", "list value"),
        ("(think 1)", "(think)"),
        ("(score 1 2)", "(score TIME OWN OPP)"),
        ("(42 hear)", "starts with a symbol"),
        ("()", "starts with a symbol"),
        ("(see 1 ((f c) 1 2)", "unbalanced"),
    ],
)
def test_malformed_messages_raise_protocol_error(text, reason):
    with pytest.raises(ProtocolError) as info:
        parse_message(text)
    assert reason in info.value.reason
    assert info.value.text == text[:CLIP_CHARS]
    assert info.value.__cause__ is None  # a deliberate check, not the safety net
