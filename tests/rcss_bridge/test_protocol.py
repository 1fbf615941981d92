"""parse_message on the recorded rcssserver 19 transcripts: every received line parses, and
values picked by hand from the transcript text come out in the right fields."""

from __future__ import annotations

import pytest

from rcss_bridge.protocol.messages import (
    ArmState,
    BodyCounts,
    ChangePlayerType,
    CheckBall,
    CoachInit,
    ErrorMessage,
    FullState,
    GlobalBall,
    Hear,
    InitReply,
    Ok,
    PlayerParam,
    PlayerType,
    Reconnect,
    Score,
    See,
    SeeGlobal,
    SenseBody,
    ServerParam,
    TeamNames,
    Think,
    UnknownMessage,
    WarningMessage,
)
from rcss_bridge.protocol.parse import parse_message
from rcss_bridge.protocol.playmodes import PlayMode
from rcss_bridge.protocol.sexp import ProtocolError

# Protocol 7 replies in init_errors.txt use positional parameters, which we do not read.
LEGACY_POSITIONAL = ("(server_param 14.02 ", "(player_param 18 3 ", "(player_type 0 1.05 ")


def test_every_received_line_parses(transcripts):
    legacy = []
    for datagram in transcripts.all_received():
        if datagram.text.startswith(LEGACY_POSITIONAL):
            with pytest.raises(ProtocolError, match="positional"):
                parse_message(datagram.text)
            legacy.append(datagram.where())
            continue
        message = parse_message(datagram.text)
        assert not isinstance(message, UnknownMessage), datagram.where()
    assert legacy == ["init_errors.txt:38", "init_errors.txt:39", "init_errors.txt:40"]


def test_handshake_init_and_parameters(transcripts):
    lines = transcripts.received("player_handshake.txt")
    assert parse_message(lines[0]) == InitReply(
        side="l", unum=2, play_mode=PlayMode.BEFORE_KICK_OFF
    )
    server = parse_message(lines[1])
    assert isinstance(server, ServerParam)
    # (ball_decay 0.94) (goal_width 14.02) (half_time 300) (game_log_dir "./") (fixed_teamname_l "")
    assert server.params["ball_decay"] == 0.94
    assert server.params["goal_width"] == 14.02
    assert server.params["half_time"] == 300
    assert server.params["game_log_dir"] == "./"
    assert server.params["fixed_teamname_l"] == ""
    player = parse_message(lines[2])
    assert isinstance(player, PlayerParam)
    assert player.params["player_types"] == 18
    assert player.params["random_seed"] == 42
    types = [parse_message(line) for line in lines[3:21]]
    assert all(isinstance(t, PlayerType) for t in types)
    assert [t.id for t in types] == list(range(18))  # type: ignore[union-attr]
    # (player_type (id 1)(player_speed_max 1.05)(stamina_inc_max 49.9988)(player_decay 0.459309)
    assert types[1].params["player_decay"] == 0.459309  # type: ignore[union-attr]
    assert "id" not in types[1].params  # type: ignore[union-attr]
    assert parse_message(lines[21]) == Ok(command="synch_see")
    assert parse_message("(think)") == Think()


def test_sense_body_after_a_dash(transcripts):
    # (sense_body 13 (view_mode high normal) (stamina 7955.2 0.88063 130550) (speed 0.19 -23)
    #  (head_angle 23) (kick 0) (dash 6) (turn 2) (say 0) (turn_neck 2) (catch 0) (move 1)
    #  (change_view 0) (change_focus 0) ...: the (dash 94.8 0.0) of cycle 12 cost 44.8 stamina.
    body = parse_message(transcripts.first("player_cycles.txt", "(sense_body 13 "))
    assert isinstance(body, SenseBody)
    assert (body.time, body.view_quality, body.view_width) == (13, "high", "normal")
    assert (body.stamina, body.effort, body.stamina_capacity) == (7955.2, 0.88063, 130550.0)
    assert (body.speed, body.speed_dir, body.head_angle) == (0.19, -23.0, 23.0)
    assert body.counts == BodyCounts(dash=6, turn=2, turn_neck=2, move=1)
    assert body.arm == ArmState(movable=0, expires=0, target_dist=0.0, target_dir=0.0, count=0)
    assert body.focus_target is None
    assert (body.collisions, body.card, body.focus_point) == ((), None, (0.0, 0.0))


def test_sense_body_arm_focus_tackle_collision(transcripts):
    # after (pointto 10 0): (arm (movable 4) (expires 19) (target 10 43) (count 1))
    pointing = parse_message(transcripts.first("player_cycles.txt", "(sense_body 31 "))
    assert isinstance(pointing, SenseBody)
    assert pointing.arm == ArmState(
        movable=4, expires=19, target_dist=10.0, target_dir=43.0, count=1
    )
    # after (attentionto our 3): (focus (target l 3) (count 1))
    attending = parse_message(transcripts.first("player_cycles.txt", "(sense_body 33 "))
    assert isinstance(attending, SenseBody)
    assert (attending.focus_target, attending.focus_count) == (("l", 3), 1)
    # the goalie after its catch: (catch 1) ... (collision (ball))
    goalie = parse_message(transcripts.first("goalie_session.txt", "(sense_body 66 "))
    assert isinstance(goalie, SenseBody)
    assert (goalie.counts.catch, goalie.collisions) == (1, ("ball",))
    # after (tackle 50) before kick-off: (tackle (expires 9) (count 1)), view wide
    tackled = next(
        m
        for m in map(parse_message, transcripts.received("player_errors.txt"))
        if isinstance(m, SenseBody) and m.tackle_count == 1
    )
    assert (tackled.tackle_expires, tackled.view_width, tackled.foul_charged) == (9, "wide", 0)


def test_see_flags_lines_ball_and_players(transcripts):
    see = parse_message(transcripts.first("player_cycles.txt", "(see 2 "))
    assert isinstance(see, See)
    assert see.time == 2
    # (see 2 ((f c) 42.5 -11) ((f c t) 44.3 -57) ... ((f p l c) 15.5 43 0 0) ...
    centre = see.landmarks[0]
    assert (centre.name, centre.is_goal, centre.distance, centre.direction) == (
        "f c",
        False,
        42.5,
        -11,
    )
    assert (centre.dist_change, centre.dir_change) == (None, None)
    penalty = next(lm for lm in see.landmarks if lm.name == "f p l c")
    assert (penalty.distance, penalty.direction, penalty.dist_change) == (15.5, 43.0, 0.0)
    goal = next(lm for lm in see.landmarks if lm.is_goal)
    assert (goal.name, goal.distance, goal.direction) == ("g r", 93.7, -23.0)
    assert len(see.landmarks) == 35
    # ((b) 44.7 -11) and ((l b) 92.8 -32)
    assert see.ball is not None
    assert (see.ball.distance, see.ball.direction) == (44.7, -11.0)
    assert [(ln.name, ln.distance, ln.direction) for ln in see.lines] == [("l b", 92.8, -32.0)]
    # ((p "Alpha" 3) 10 58 0 0 155 155 t): a tackling teammate with body and head direction
    mate = see.players[0]
    assert (mate.team, mate.unum, mate.goalie, mate.distance, mate.direction) == (
        "Alpha", 3, False, 10.0, 58.0
    )  # fmt: skip
    assert (mate.body_dir, mate.head_dir, mate.tackling, mate.kicking) == (
        155.0,
        155.0,
        True,
        False,
    )
    # ((p "Alpha") 36.6 35): too far for a number; ((p "Beta") 90 -22)
    far = see.players[6]
    assert (far.team, far.unum, far.distance, far.direction, far.body_dir) == (
        "Alpha", None, 36.6, 35.0, None
    )  # fmt: skip
    assert sum(p.team == "Beta" for p in see.players) == 11


def test_see_partial_and_out_of_view_forms(transcripts):
    # ((p "Alpha" 1 goalie) 3 0 0 0 0 0) ((P) 3 180) in the handshake's first see
    first = parse_message(transcripts.first("player_handshake.txt", "(see 0 "))
    assert isinstance(first, See)
    keeper, behind = first.players[0], first.players[1]
    assert (keeper.team, keeper.unum, keeper.goalie, keeper.in_view) == ("Alpha", 1, True, True)
    assert (behind.team, behind.unum, behind.in_view, behind.direction) == (None, None, False, 180)
    # ((p "Alpha") 36.6 -23 k): a far kicker; ((p "Alpha" 1 goalie) 18.2 32 -0 -0.5 -90 -90)
    see4 = parse_message(transcripts.first("player_cycles.txt", "(see 4 "))
    assert isinstance(see4, See)
    assert [p.kicking for p in see4.players if p.unum is None] == [False, True, False]
    assert see4.players[0].dir_change == -0.5
    # ((f p l t) 5.8 4 -0.232 0.8)
    see34 = parse_message(transcripts.first("player_cycles.txt", "(see 34 "))
    assert isinstance(see34, See)
    near = next(lm for lm in see34.landmarks if lm.name == "f p l t")
    assert (near.dist_change, near.dir_change) == (-0.232, 0.8)
    # the goalie feels the ball behind it: ((B) 1 -180)
    see63 = parse_message(transcripts.first("goalie_session.txt", "(see 63 "))
    assert isinstance(see63, See)
    assert see63.ball is not None
    assert (see63.ball.in_view, see63.ball.distance, see63.ball.direction) == (False, 1.0, -180.0)


def test_protocol_3_see_with_long_names(transcripts):
    # (see 0 ((flag c t) 6.7 26 0 0) ... ((goal r) 69.4 32) ... ((player Alpha 1) 3 0 0 0)
    #  ((Player) 3 180) ((player Beta 1) 9 0 0 0))
    see = parse_message(transcripts.first("init_errors.txt", "(see 0 "))
    assert isinstance(see, See)
    assert see.landmarks[0].name == "f c t"
    assert ("g r", True) in [(lm.name, lm.is_goal) for lm in see.landmarks]
    assert [(p.team, p.unum, p.in_view) for p in see.players] == [
        ("Alpha", 1, True),
        (None, None, False),
        ("Beta", 1, True),
    ]
    sense = parse_message(transcripts.first("init_errors.txt", "(sense_body 0 "))
    assert isinstance(sense, SenseBody)
    assert (sense.stamina_capacity, sense.speed_dir) == (None, None)


def test_see_global_true_ball_and_players(transcripts):
    view = parse_message(transcripts.first("trainer_session.txt", "(see_global 45 "))
    assert isinstance(view, SeeGlobal)
    assert not view.is_look
    # ((b) 15.5289 5.02153 0.627353 0.000124456): the ball moved with (move (ball) 10 5 0 1 0)
    assert view.ball == GlobalBall(x=15.5289, y=5.02153, vx=0.627353, vy=0.000124456)
    assert [(g.name, g.x, g.y) for g in view.landmarks] == [("g r", 52.5, 0.0), ("g l", -52.5, 0.0)]
    assert len(view.players) == 22
    # ((p "Alpha" 1 goalie) -48.952 -0.366784 9.51523e-05 -0.000389389 41 0 k)
    keeper = view.players[0]
    assert (keeper.team, keeper.unum, keeper.goalie, keeper.kicking) == ("Alpha", 1, True, True)
    assert (keeper.x, keeper.y, keeper.vx, keeper.vy) == (
        -48.952,
        -0.366784,
        9.51523e-05,
        -0.000389389,
    )
    # ((p "Alpha" 2) -10.1426 -0.0144921 -0.000383999 -7.32574e-05 -167 -51 -157): pointing
    striker = view.players[1]
    assert (striker.body, striker.neck, striker.point_dir) == (-167.0, -51.0, -157.0)
    assert view.players[0].point_dir is None


def test_look_reply_is_a_global_view(transcripts):
    look = parse_message(transcripts.first("trainer_session.txt", "(ok look 0 "))
    assert isinstance(look, SeeGlobal)
    assert look.is_look
    assert look.ball == GlobalBall(0.0, 0.0, 0.0, 0.0)
    # ((p "Alpha" 1 goalie) -3 -37 0 0 0 0): players wait beside the pitch before kick-off
    assert (look.players[0].x, look.players[0].y, look.players[0].goalie) == (-3.0, -37.0, True)
    late = parse_message(transcripts.first("noreferee_session.txt", "(ok look 8 "))
    assert isinstance(late, SeeGlobal)
    assert late.ball is not None
    assert (late.ball.x, late.ball.y, late.ball.vx, late.ball.vy) == (
        -0.377508, 40.7814, -0.154717, 1.8012
    )  # fmt: skip


def test_fullstate_is_global_and_exact(transcripts):
    # (fullstate 3 (pmode play_on) (vmode high normal) (count 0 1 0 0 1 0 0 0 0) (arm ...)
    #  (score 0 0) ((b) 0 0 0 0) ((p l 1 g 0) -50 0 0 0 0 0 (focus_point 0 0)
    #  (stamina 8000 1 1 130600)) ((p l 2 1) -9.6544 5.01606 0.158738 0.00737844 0 0
    #  (focus_point 0 0) (stamina 7970 0.88063 1 130550)) ((p r 1 g 0) 50 0 ...))
    state = parse_message(transcripts.first("fullstate_cycles.txt", "(fullstate 3 "))
    assert isinstance(state, FullState)
    assert (state.time, state.play_mode, state.view_width) == (3, PlayMode.PLAY_ON, "normal")
    assert state.counts == (0, 1, 0, 0, 1, 0, 0, 0, 0)
    assert (state.score_own, state.score_opp, state.ball) == (0, 0, GlobalBall(0, 0, 0, 0))
    keeper, striker, opponent = state.players
    assert (keeper.side, keeper.unum, keeper.goalie, keeper.player_type) == ("l", 1, True, 0)
    assert (striker.side, striker.unum, striker.goalie, striker.player_type) == ("l", 2, False, 1)
    assert (striker.x, striker.y, striker.vx, striker.vy) == (
        -9.6544,
        5.01606,
        0.158738,
        0.00737844,
    )
    assert (striker.stamina, striker.effort, striker.recovery) == (7970.0, 0.88063, 1.0)
    assert (striker.stamina_capacity, striker.focus_dist, striker.point_dir) == (
        130550.0,
        0.0,
        None,
    )
    assert (opponent.side, opponent.x) == ("r", 50.0)


def test_hear_forms_of_players_and_trainer(transcripts):
    assert parse_message("(hear 0 referee kick_off_l)") == Hear(0, "referee", "kick_off_l")
    assert parse_message('(hear 19 self "ping")') == Hear(19, "self", "ping", quoted=True)
    trainer_lines = transcripts.received("trainer_session.txt")
    assert "(hear referee 62 goal_l_1)" in trainer_lines
    assert parse_message("(hear referee 62 goal_l_1)") == Hear(62, "referee", "goal_l_1")
    assert parse_message('(hear 18 (p "Alpha" 2) "ping")') == Hear(
        18, "player", "ping", quoted=True, team="Alpha", unum=2
    )
    # a goalie's say, as rcssserver 19 sent it to the trainer in a game against helios-base
    assert parse_message('(hear 176 (p "away" 1 goalie) "BdUU9oaerm")') == Hear(
        176, "player", "BdUU9oaerm", quoted=True, team="away", unum=1
    )
    with pytest.raises(ProtocolError, match="UNUM"):
        parse_message('(hear 176 (p "away" 1 keeper) "x")')
    # the trainer's own (say hello) comes back quoted, so it is not a referee call
    assert parse_message('(hear 74 referee "hello")') == Hear(74, "referee", "hello", quoted=True)


def test_init_errors_map_to_error_messages_in_order(transcripts):
    replies = [
        message
        for text in transcripts.received("init_errors.txt")
        if not text.startswith(LEGACY_POSITIONAL)
        and isinstance(
            message := parse_message(text), ErrorMessage | InitReply | CoachInit | Reconnect
        )
    ]
    texts = [m.text if isinstance(m, ErrorMessage) else type(m).__name__ for m in replies]
    full = "no_more_player_or_goalie_or_illegal_client_version"
    assert texts == [
        "InitReply", full, "InitReply", "no_more_team", "illegal_teamname", full,
        "InitReply", "InitReply", "unknown_command", "illegal_teamname_or_too_long_teamname",
        "illegal_teamname", "InitReply", "InitReply", full, full, "CoachInit",
        "already_have_offline_coach", "CoachInit", "already_have_coach", "no_such_team",
        "Reconnect", "Reconnect", "connected_offline_coach_without_coach_mode",
    ]  # fmt: skip
    assert replies[-2] == Reconnect(side="r", play_mode=PlayMode.BEFORE_KICK_OFF)
    assert replies[15] == CoachInit(side=None)
    assert replies[17] == CoachInit(side="l")


def test_player_and_trainer_error_replies(transcripts):
    player = [parse_message(text) for text in transcripts.received("player_errors.txt")]
    errors = [m for m in player if isinstance(m, ErrorMessage)]
    assert errors == [ErrorMessage("illegal_command_form")] * 6
    assert WarningMessage("message_not_null_terminated") in player
    assert Score(time=0, own=0, opp=0) in player
    assert Ok("gaussian_see") in player
    trainer = [parse_message(text) for text in transcripts.received("trainer_session.txt")]
    assert [m.text for m in trainer if isinstance(m, ErrorMessage)] == [
        "illegal_mode",
        "illegal_object_form",
        "unknown_command",
    ]


def test_trainer_replies(transcripts):
    trainer = [parse_message(text) for text in transcripts.received("trainer_session.txt")]
    assert trainer[0] == CoachInit(side=None)
    assert TeamNames(left="Alpha", right="Beta") in trainer
    assert Ok("ear", ("on",)) in trainer
    assert Ok("eye", ("off",)) in trainer
    assert Ok("change_player_type", ("Alpha", 5, 3)) in trainer
    checks = [m for m in trainer if isinstance(m, CheckBall)]
    assert [(c.time, c.status) for c in checks] == [
        (0, "in_field"), (42, "in_field"), (58, "in_field"), (62, "goal_r"), (70, "in_field"),
    ]  # fmt: skip


def test_change_player_type_for_teammates_and_opponents(transcripts):
    lines = transcripts.received("player_cycles.txt")
    assert parse_message(lines[0]) == ChangePlayerType(unum=2, player_type=1)
    assert parse_message(lines[10]) == ChangePlayerType(unum=2, player_type=None)
