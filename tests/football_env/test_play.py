"""The match CLI: result summary arithmetic, the batched match loop, argument checking."""

from __future__ import annotations

import math
import re
import subprocess
import sys

import imageio.v2 as imageio
import numpy as np
import pytest

from football_env import core
from football_env.observation import Observation, observe
from football_env.params import AWAY, HOME, EnvParams
from football_env.replay.play import format_table, main, play_games, summarise
from football_env.replay.recording import MatchRecording
from football_env.replay.render import frame_size
from football_env.teams import make_team


def test_summarise_worked_example() -> None:
    scores = np.array([[2, 1], [0, 0], [1, 3], [4, 0]])
    summary = summarise(scores)
    # Home outcomes 1, 0.5, 0, 1: W/D/L 2/1/1, mean 2.5 / 4 = 0.625.
    assert (summary.games, summary.wins, summary.draws, summary.losses) == (4, 2, 1, 1)
    assert summary.mean_outcome == pytest.approx(0.625)
    # Deviations .375, -.125, -.625, .375; squares sum .6875; / 3 = .229167; sqrt = .478714;
    # standard error .478714 / sqrt(4) = .239357.
    assert summary.outcome_stderr == pytest.approx(0.239357, abs=1e-6)
    assert summary.home_goals_per_game == pytest.approx(7 / 4)
    assert summary.away_goals_per_game == pytest.approx(4 / 4)


def test_summarise_one_game_has_no_standard_error() -> None:
    summary = summarise(np.array([[0, 2]]))
    assert (summary.wins, summary.draws, summary.losses) == (0, 0, 1)
    assert math.isnan(summary.outcome_stderr)
    with pytest.raises(ValueError, match=r"\[G, 2\]"):
        summarise(np.zeros((0, 2)))


class TowardsBall:
    """Stand-in deterministic team: turn towards the ball when seen and run at it."""

    def act(self, obs: Observation) -> np.ndarray:
        ball = obs["ball"]  # [B, N, 5]: visible, ego x, ego y, ...
        angle = np.arctan2(ball[..., 2], ball[..., 1])
        rotate = np.where(ball[..., 0] > 0, np.clip(-angle / 0.4, -1, 1), 1.0)
        move = np.where(ball[..., 0] > 0, 1.0, 0.0)
        return np.stack([move, rotate], axis=-1)


def test_play_games_matches_games_played_one_by_one() -> None:
    params = EnvParams(team_sizes=(2, 3), episode_length=40)
    scores, seconds = play_games(params, TowardsBall(), TowardsBall(), num_games=3, seed=5)
    assert scores.shape == (3, 2)
    assert seconds > 0
    # Reference loop: each game alone from its own stream (seed 5, game k).
    for k in range(3):
        state = core.reset(params, num_games=1, seed=5, first_game=k)
        team = TowardsBall()
        for _ in range(40):
            home, _ = observe(state, params, 0)
            away, _ = observe(state, params, 1)
            actions = np.concatenate([team.act(home), team.act(away)], axis=1)
            state, out = core.step(state, actions, params, auto_reset=False)
        np.testing.assert_array_equal(scores[k], out.final_score[0])


def test_format_table_lists_every_statistic() -> None:
    params = EnvParams(team_sizes=(3, 5), episode_length=50)
    table = format_table(
        summarise(np.array([[1, 0], [2, 2]])),
        names=("naive", "teamwork"),
        params=params,
        seed=4,
        steps_per_second=12345.6,
    )
    assert "naive (home, 3) vs teamwork (away, 5)" in table
    assert "2 x 50 steps, seed 4" in table
    assert re.search(r"home W/D/L\s+1 / 1 / 0", table)
    # Outcomes 1, 0.5: mean 0.75, s.d. 0.353553, s.e. 0.25.
    assert re.search(r"home outcome\s+0\.750 ± 0\.250", table)
    assert re.search(r"home goals/game\s+1\.50", table)
    assert re.search(r"away goals/game\s+1\.00", table)
    assert re.search(r"game-steps/s\s+12,346", table)


def wdl(output: str) -> tuple[int, int, int]:
    match = re.search(r"home W/D/L\s+(\d+) / (\d+) / (\d+)", output)
    assert match is not None, output
    wins, draws, losses = (int(g) for g in match.groups())
    return wins, draws, losses


def test_cli_tiny_match_with_gif(tmp_path, capsys) -> None:
    video = tmp_path / "tmp" / "x.gif"
    argv = ["--home", "naive", "--away", "teamwork", "--team-size", "2", "--games", "4"]
    assert main([*argv, "--steps", "50", "--seed", "1", "--video", str(video)]) == 0
    out = capsys.readouterr().out
    assert "naive (home, 2) vs teamwork (away, 2)" in out
    assert "4 x 50 steps, seed 1" in out
    assert sum(wdl(out)) == 4
    assert re.search(r"home outcome\s+\d\.\d{3} ± \d\.\d{3}", out)
    assert re.search(r"game-steps/s\s+[\d,]+", out)
    assert f"{video} (51 frames, game 0)" in out
    frames = imageio.mimread(video)
    assert len(frames) == 51  # kick-off + 50 steps
    assert frames[0].shape[:2] == frame_size(EnvParams.for_team_size(2))


def test_cli_asymmetric_teams_and_scale(tmp_path, capsys) -> None:
    video = tmp_path / "m.mp4"
    argv = ["--home", "random", "--away", "naive", "--home-size", "1", "--away-size", "3"]
    assert main([*argv, "--games", "2", "--steps", "5", "--video", str(video), "--scale", "2"]) == 0
    out = capsys.readouterr().out
    assert "random (home, 1) vs naive (away, 3)" in out
    with imageio.get_reader(video) as reader:
        frames = list(reader.iter_data())
    assert len(frames) == 6
    assert frames[0].shape == (168, 220, 3)  # (84 * 2, 110 * 2)


def test_cli_records_game_0_of_the_table_for_the_replay(tmp_path, capsys) -> None:
    saved, page = tmp_path / "rec" / "m.npz", tmp_path / "m.html"
    argv = ["--home", "random", "--away", "naive", "--team-size", "2", "--games", "3"]
    assert (
        main([*argv, "--steps", "60", "--seed", "4", "--record", str(saved), "--html", str(page)])
        == 0
    )
    out = capsys.readouterr().out
    assert f"{saved} (game 0)" in out
    assert f"{page} (game 0)" in out
    recording = MatchRecording.load(saved)
    assert recording.team_names == ("random", "naive")
    assert (recording.num_steps, recording.num_games, recording.game) == (60, 3, 0)
    assert "random" in page.read_text()
    # The recorded game is game 0 of the batch the table summarises, even with a random team:
    # the same batch is played again with the same seeded teams.
    params = EnvParams(team_sizes=(2, 2), episode_length=60)
    home, away = make_team("random", params, HOME, seed=4), make_team("naive", params, AWAY, seed=5)
    scores, _ = play_games(params, home, away, num_games=3, seed=4)
    np.testing.assert_array_equal(recording.score[-1], scores[0])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--home", "messi"], "invalid choice: 'messi'"),
        (["--team-size", "12"], r"team size must be in 1\.\.11, got 12"),
        (["--away-size", "0"], r"team size must be in 1\.\.11, got 0"),
        (["--games", "0"], "expected a positive integer, got 0"),
        (["--video", "out/match.avi"], r"unknown extension '\.avi', use one of \.mp4, \.gif"),
        (
            ["--html", "out/match.htm"],
            r"--html out/match\.htm: unknown extension '\.htm', use \.html",
        ),
        (["--record", "out/match.npy"], r"unknown extension '\.npy', use \.npz"),
    ],
)
def test_cli_rejects_bad_arguments(argv: list[str], message: str, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert re.search(message, capsys.readouterr().err)


def test_module_entry_point_runs() -> None:
    argv = ["--team-size", "1", "--games", "2", "--steps", "3"]
    result = subprocess.run(
        [sys.executable, "-m", "football_env.replay.play", *argv],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    assert sum(wdl(result.stdout)) == 2
