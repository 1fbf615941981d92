"""`python -m rcss_bridge.gap`: the server's motion recorded and predicted.

`gap_recordings.npz` is what `python -m rcss_bridge.gap --save` recorded on rcssserver 19.0.0
(61 scenarios, the server's noise on); the live test records a few scenarios again.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from football_env.server_model import SERVER_MODEL
from rcss_bridge import gap

RECORDED = Path(__file__).parents[1] / "fixtures" / "rcss" / "gap_recordings.npz"
live = pytest.mark.skipif(shutil.which("rcssserver") is None, reason="rcssserver is not on PATH")


@pytest.fixture(scope="module")
def recordings() -> list[gap.Recording]:
    return gap.load(RECORDED)


def test_the_recordings_are_the_standard_scenarios(recordings) -> None:
    expected = gap.scenarios()
    assert [(r.group, r.name) for r in recordings] == [(s.group, s.name) for s in expected]
    for r, s in zip(recordings, expected, strict=True):
        assert r.commands.shape == (gap.HORIZON, 2, 3)
        assert r.pos.shape == (gap.HORIZON + 1, 2, 2)
        np.testing.assert_allclose(r.commands, np.array(s.commands))


def test_save_and_load_keep_every_array(recordings, tmp_path) -> None:
    path = tmp_path / "again.npz"
    gap.save(recordings[:5], path)
    again = gap.load(path)
    for a, b in zip(recordings[:5], again, strict=True):
        assert (a.group, a.name) == (b.group, b.name)
        for name in ("commands", "pos", "body", "vel", "ball_pos", "ball_vel"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def _noise_bound(r: gap.Recording) -> float:
    """The most the server's player noise can move a player in one cycle: player_rand of the
    fastest speed in the recording, plus a collision's push: up to 0.3 m where players run
    into each other or the ball, 1 cm where a kick sends the ball through its kicker."""
    top = float(np.linalg.norm(r.vel, axis=-1).max()) / SERVER_MODEL.player_decay
    return SERVER_MODEL.player_rand * top * 1.05 + (0.3 if r.group == "collision" else 0.01)


def test_the_server_physics_predicts_every_cycle_within_the_servers_noise(recordings) -> None:
    for r in recordings:
        errors = gap.predict(r, "rcss")
        assert errors.player_1 <= _noise_bound(r) + 1e-3, (r.group, r.name, errors)
        # the ball: ball_rand of its speed, or a kick's noise of up to kick_rand
        assert errors.ball_1 <= 0.1 + 1e-3, (r.group, r.name, errors)
        if r.group == "turn":  # turns: player_rand of the angle turned, at most 18 degrees
            assert errors.heading_1 <= 10.0, (r.group, r.name, errors)


def test_the_papers_physics_is_far_off_where_it_can_say(recordings) -> None:
    moved = [r for r in recordings if r.group in ("dash", "turn")]
    server = [gap.predict(r, "rcss") for r in moved]
    paper = [gap.predict(r, "paper") for r in moved]
    kept = [(s, p) for s, p in zip(server, paper, strict=True) if not math.isnan(p.player_1)]
    assert len(kept) == 3 + 3 + 12  # dashes ahead and back at 3 powers, every turn
    assert np.mean([p.player_h for _, p in kept]) > 10 * np.mean([s.player_h for s, _ in kept])
    kicks = [gap.predict(r, "paper") for r in recordings if r.group == "kick"]
    assert all(math.isnan(e.player_1) for e in kicks)  # a kick has no [move, rotate]


def test_fit_recovers_the_servers_constants_from_half_the_recordings(recordings) -> None:
    fit_on, held = gap.split(recordings)
    assert len(fit_on) + len(held) == len(recordings)
    assert {r.group for r in fit_on} == {r.group for r in held}
    fitted = gap.fit(fit_on)
    for name in gap.FITTED:
        assert getattr(fitted, name) == pytest.approx(getattr(SERVER_MODEL, name), rel=0.1), name


def test_fit_says_what_it_lacks(recordings) -> None:
    with pytest.raises(ValueError, match="no recording has a dash"):
        gap.fit([r for r in recordings if r.group != "dash"])


def test_the_command_prints_both_tables(capsys) -> None:
    gap.main(["--load", str(RECORDED)])
    out = capsys.readouterr().out
    assert "| kick_power_rate | 0.027 |" in out
    assert '| dash | 9 | `physics="rcss"` |' in out
    assert "held-out" in out


def test_a_missing_recording_file_is_one_line(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as stop:
        gap.main(["--load", str(tmp_path / "none.npz")])
    assert stop.value.code == 2
    assert "--load: no file" in capsys.readouterr().err


@live
def test_recording_the_live_server_matches_the_server_physics() -> None:
    chosen = [s for s in gap.scenarios() if s.name in (
        "power 100 dir 0", "moment 90 speed 0.6", "dist 0.75 angle 45 dir 60", "speed 2",
        "two players, offset 0.2")]  # fmt: skip
    assert len(chosen) == 5
    for r in gap.record(chosen):
        errors = gap.predict(r, "rcss")
        assert errors.player_1 <= _noise_bound(r) + 1e-3, (r.group, r.name, errors)
        assert errors.ball_1 <= 0.1 + 1e-3, (r.group, r.name, errors)
