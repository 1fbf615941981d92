"""Command builders write exactly what the recorded clients sent (client -> server lines)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from rcss_bridge.protocol import commands
from rcss_bridge.protocol.playmodes import PlayMode
from rcss_bridge.protocol.sexp import SExpr, as_text, parse_sexps

# Sent lines that are malformed on purpose (player_errors.txt, init_errors.txt,
# trainer_session.txt) or use commands we do not build.
NOT_BUILT = {
    "(dash abc)",
    "(kick)",
    "(foo)",
    "dash 50",
    "(bogus_cmd 1 2)",
    "(hello)",
    "(dash (l 50 0) (r 60 0))",
    "(gaussian_see)",
}
# Sent lines the builders refuse to write, with the call that tries.
REJECTED = {
    '(init "Al pha" (version 19))': lambda: commands.init_player("Al pha"),
    "(init ThisTeamNameIsWayTooLongForTheServer (version 19))": lambda: commands.init_player(
        "ThisTeamNameIsWayTooLongForTheServer"
    ),
    "(change_mode bogus_mode)": lambda: commands.change_mode("bogus_mode"),
    "(change_view narrow low)": lambda: commands.change_view("narrow low"),
    '(say "hello world")': lambda: commands.say("hello world"),  # 11 > say_msg_size 10
    "(move (ball))": lambda: commands.move_ball(),  # type: ignore[call-arg]
}

NUMERIC = {
    "dash": commands.dash,
    "turn": commands.turn,
    "kick": commands.kick,
    "turn_neck": commands.turn_neck,
    "catch": commands.catch,
    "tackle": commands.tackle,
    "move": commands.move,
    "pointto": commands.pointto,
}
NO_ARGS = {
    "done": commands.done,
    "look": commands.look,
    "check_ball": commands.check_ball,
    "start": commands.start,
    "recover": commands.recover,
    "team_names": commands.team_names,
    "score": commands.score,
    "sense_body": commands.sense_body,
}


def rebuild(command: list[SExpr]) -> str:
    """Call the builder for a parsed sent command with the arguments it carried."""
    head, args = command[0], command[1:]
    if head in NO_ARGS and not args:
        return NO_ARGS[head]()
    if head == "move" and isinstance(args[0], list):  # the trainer's move
        target, numbers = args[0], args[1:]
        if target == ["ball"]:
            if len(numbers) == 5:
                assert numbers[2] == 0  # the ignored direction slot
                return commands.move_ball(*numbers[:2], *numbers[3:])  # type: ignore[arg-type]
            return commands.move_ball(*numbers)  # type: ignore[arg-type]
        _, team, unum = target
        return commands.move_player(team, unum, *numbers)  # type: ignore[arg-type]
    if head in NUMERIC:
        return NUMERIC[head](*args)  # type: ignore[operator]
    if head == "init" and isinstance(args[0], list):  # (init (version 19))
        return commands.init_trainer(version=args[0][1])  # type: ignore[arg-type]
    if head == "init":
        version = next((a[1] for a in args[1:] if a[0] == "version"), None)  # type: ignore[index]
        goalie = ["goalie"] in args
        return commands.init_player(args[0], version=version, goalie=goalie)  # type: ignore[arg-type]
    builders = {
        "reconnect": commands.reconnect,
        "change_mode": commands.change_mode,
        "change_view": commands.change_view,
        "attentionto": commands.attentionto,
        "change_player_type": commands.change_player_type,
        "eye": lambda on: commands.eye(on == "on"),
        "ear": lambda on: commands.ear(on == "on"),
    }
    return builders[head](*args)  # type: ignore[operator,index]


def test_builders_reproduce_every_sent_line(transcripts):
    sent = transcripts.all_sent()
    assert len(sent) > 100
    built = set()
    for text in sent - NOT_BUILT - REJECTED.keys():
        (command,) = parse_sexps(text)
        if command[0] == "say":  # quoted for players, a bare word for the trainer
            word = as_text(command[1])
            rebuilt = (
                commands.say(word) if text.startswith('(say "') else commands.trainer_say(word)
            )
        else:
            rebuilt = rebuild(command)
        assert rebuilt == text
        built.add(text)
    assert len(built) == len(sent) - len(NOT_BUILT) - len(REJECTED)


@pytest.mark.parametrize("text", sorted(REJECTED))
def test_builders_reject_what_the_server_refused_or_ignored(transcripts, text):
    assert text in transcripts.all_sent()
    with pytest.raises((ValueError, TypeError)):
        REJECTED[text]()


@pytest.mark.parametrize(
    ("built", "expected"),
    [
        (commands.init_player("Alpha"), "(init Alpha (version 19))"),
        (commands.init_player("Beta", goalie=True), "(init Beta (version 19) (goalie))"),
        (commands.init_trainer(), "(init (version 19))"),
        (commands.dash(80), "(dash 80)"),
        (commands.dash(-69.8, 0.0), "(dash -69.8 0.0)"),
        (commands.turn(60), "(turn 60)"),
        (commands.kick(78.2, 90.1), "(kick 78.2 90.1)"),
        (commands.catch(52.0), "(catch 52.0)"),
        (commands.tackle(50), "(tackle 50)"),
        (commands.move_ball(0, 0), "(move (ball) 0 0)"),
        (commands.move_ball(48, 0, vx=2.5, vy=0), "(move (ball) 48 0 0 2.5 0)"),
        (commands.move_player("Alpha", 2, -10, 0, 0), "(move (player Alpha 2) -10 0 0)"),
        (commands.move_player("Beta", 7, 20, 0, 180, 0, 0), "(move (player Beta 7) 20 0 180 0 0)"),
        (commands.change_mode(PlayMode.PLAY_ON), "(change_mode play_on)"),
        (commands.eye(True), "(eye on)"),
        (commands.ear(True), "(ear on)"),
        (commands.recover(), "(recover)"),
        (commands.start(), "(start)"),
        (commands.look(), "(look)"),
        (commands.done(), "(done)"),
    ],
)
def test_builders_write_the_transcript_commands(transcripts, built, expected):
    assert built == expected
    assert expected in transcripts.all_sent()


def test_commands_the_transcripts_do_not_show():
    assert commands.move(-10, 5.25) == "(move -10 5.25)"
    assert commands.tackle(-30.0, foul=False) == "(tackle -30.0 off)"
    assert commands.pointto(None) == "(pointto off)"
    assert commands.attentionto(None) == "(attentionto off)"
    assert commands.bye() == "(bye)"
    assert commands.dash(50) + commands.done() == "(dash 50)(done)"


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (80, "80"),
        (-3, "-3"),
        (-69.8, "-69.8"),
        (0.0, "0.0"),
        (-0.0, "0.0"),
        (-1e-9, "0.0"),  # rounds to zero; no "-0.0"
        (52.0, "52.0"),
        (1 / 3, "0.3333"),
        (0.1 + 0.2, "0.3"),
        (1e-7, "0.0"),
        (2.71828, "2.7183"),
        (-123456.5, "-123456.5"),
        (np.float32(69.8), "69.8"),  # float32 noise stays below 4 decimals
        (np.float64(-12.5), "-12.5"),
        (np.int64(5), "5"),
    ],
)
def test_format_number(value, text):
    assert commands.format_number(value) == text


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, np.float32("nan")])
def test_non_finite_arguments_are_refused(value):
    with pytest.raises(ValueError, match="finite"):
        commands.dash(value)


@pytest.mark.parametrize("value", [True, "5", None, [1]])
def test_non_numbers_are_refused(value):
    with pytest.raises(TypeError):
        commands.turn(value)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: commands.init_player(""), "team name"),
        (lambda: commands.init_player("Al(pha"), "team name"),
        (lambda: commands.init_player("Alpha", version=0), "protocol version"),
        (lambda: commands.reconnect("Beta", 12), "uniform number"),
        (lambda: commands.reconnect("Beta", True), "uniform number"),
        (lambda: commands.say('a"b'), "say message"),
        (lambda: commands.say("(x)"), "say message"),
        (lambda: commands.say(""), "say message"),
        (lambda: commands.trainer_say("two words"), "one printable word"),
        (lambda: commands.move_ball(0, 0, vx=1.0), "both vx and vy"),
        (lambda: commands.move_player("Alpha", 2, 0, 0, vx=1.0, vy=0.0), "needs both"),
        (lambda: commands.pointto(10.0), "needs a direction"),
        (lambda: commands.attentionto("their", 3), "'our' or 'opp'"),
        (lambda: commands.change_player_type("Alpha", 5, 2.5), "player type"),  # type: ignore[arg-type]
        (lambda: commands.change_mode(""), "unknown play mode"),
    ],
)
def test_invalid_arguments_are_refused(call, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        call()
