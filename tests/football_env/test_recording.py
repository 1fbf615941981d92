"""Match recordings: what a recorded game holds, the file round trip, damaged files."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from football_env import core
from football_env.observation import observe
from football_env.params import AWAY, HOME, EnvParams
from football_env.replay.recording import (
    FORMAT,
    VERSION,
    Goal,
    MatchRecording,
    Recorder,
    RecordingError,
    play_states,
    record_match,
    record_states,
)
from football_env.teams import make_team

PARAMS = EnvParams(team_sizes=(2, 3), episode_length=30)


def bots(params: EnvParams = PARAMS) -> tuple:
    return make_team("naive", params, HOME, seed=4), make_team("random", params, AWAY, seed=5)


def hand_made(score: list[list[int]], params: EnvParams = PARAMS) -> MatchRecording:
    """A recording with player k of frame t at (t + k, -k) and all headings t / 10."""
    frames, players = len(score), params.num_players
    t = np.arange(frames, dtype=np.float32)[:, None]  # [T+1, 1]
    k = np.arange(players, dtype=np.float32)[None, :]  # [1, P]
    pos = np.stack(np.broadcast_arrays(t + k, -k), axis=-1)  # [T+1, P, 2]
    return MatchRecording(
        params,
        pos=pos,
        heading=np.broadcast_to(t / 10, (frames, players)),
        ball_pos=np.stack([t[:, 0], 2 * t[:, 0]], axis=-1),
        score=np.array(score),
        team_names=("blue", "red"),
        seed=9,
    )


def test_a_recorded_bot_match_equals_the_game_stepped_by_hand() -> None:
    recording = record_match(PARAMS, *bots(), seed=3, num_games=3, game=1, steps=25)
    assert recording.pos.shape == (26, 5, 2)
    assert recording.pos.dtype == recording.heading.dtype == np.float32
    assert (recording.seed, recording.num_games, recording.game) == (3, 3, 1)
    # Reference loop: the same batch of 3 games from seed 3, the same seeded bots.
    home, away = bots()
    state = core.reset(PARAMS, num_games=3, seed=3)
    for k in range(26):
        if k:
            actions = np.concatenate(
                [
                    home.act(observe(state, PARAMS, HOME)[0]),
                    away.act(observe(state, PARAMS, AWAY)[0]),
                ],
                axis=1,
            )
            state, _ = core.step(state, actions, PARAMS, auto_reset=False)
        np.testing.assert_array_equal(recording.pos[k], state.pos[1].astype(np.float32))
        np.testing.assert_array_equal(recording.heading[k], state.heading[1].astype(np.float32))
        np.testing.assert_array_equal(recording.ball_pos[k], state.ball_pos[1].astype(np.float32))
        np.testing.assert_array_equal(recording.score[k], state.score[1])


def test_play_match_yields_the_kickoff_and_one_new_state_per_step() -> None:
    states = list(play_states(PARAMS, *bots(), seed=0, steps=4))
    assert [int(s.t[0]) for s in states] == [0, 1, 2, 3, 4]
    assert len({id(s) for s in states}) == 5
    with pytest.raises(ValueError, match=r"steps must be in 1\.\.30"):
        next(play_states(PARAMS, *bots(), seed=0, steps=31))


def test_goals_are_where_the_score_goes_up() -> None:
    recording = hand_made([[0, 0], [0, 0], [1, 0], [1, 0], [1, 1], [2, 1]])
    # Home scores in the steps to frames 2 and 5, away in the step to frame 4.
    assert recording.goals == (Goal(2, HOME), Goal(4, AWAY), Goal(5, HOME))
    assert recording.num_steps == 5
    assert hand_made([[0, 0]]).goals == ()


def test_round_trip_is_exact(tmp_path) -> None:
    recording = record_match(PARAMS.replace(shaping=False), *bots(), seed=2, steps=30)
    path = recording.save(tmp_path / "games" / "match")  # folders made, suffix added
    assert path == tmp_path / "games" / "match.npz"
    back = MatchRecording.load(path)
    for key in ("pos", "heading", "ball_pos", "score"):
        np.testing.assert_array_equal(getattr(back, key), getattr(recording, key))
        assert getattr(back, key).dtype == getattr(recording, key).dtype
    assert back.params == recording.params
    assert back.metadata() == recording.metadata()
    assert back.metadata()["format"] == FORMAT
    assert back.goals == recording.goals


def test_arrays_are_read_only_and_shapes_are_checked() -> None:
    recording = hand_made([[0, 0], [1, 0]])
    with pytest.raises(ValueError, match="read-only"):
        recording.pos[0, 0, 0] = 1.0
    with pytest.raises(RecordingError, match=r"heading has shape \(2, 4\), expected \(2, 5\)"):
        MatchRecording(
            PARAMS,
            pos=recording.pos,
            heading=np.zeros((2, 4)),
            ball_pos=recording.ball_pos,
            score=recording.score,
        )
    with pytest.raises(RecordingError, match="game 2 is outside the batch of 2"):
        MatchRecording(
            PARAMS,
            pos=recording.pos,
            heading=recording.heading,
            ball_pos=recording.ball_pos,
            score=recording.score,
            num_games=2,
            game=2,
        )


def test_a_frame_as_a_state() -> None:
    recording = hand_made([[0, 0], [0, 0], [1, 0]])
    state = recording.state(2)
    # Frame 2: player k at (2 + k, -k), heading 0.2, ball (2, 4), score 1-0, step 2.
    np.testing.assert_allclose(state.pos[0, 3], [5.0, -3.0])
    np.testing.assert_allclose(state.heading[0], 0.2, rtol=1e-6)
    np.testing.assert_allclose(state.ball_pos[0], [2.0, 4.0])
    assert state.score[0].tolist() == [1, 0]
    assert state.t[0] == 2
    with pytest.raises(IndexError, match=r"outside 0\.\.2"):
        recording.state(3)


def test_recorder_rejects_a_reset_and_keeps_a_mid_episode_start() -> None:
    params = PARAMS.replace(episode_length=5)
    state = core.reset(params, num_games=2, seed=1)
    recorder = Recorder(params, game=1, num_games=2)
    actions = np.zeros((2, params.num_players, 2))
    for _ in range(2):
        state, _ = core.step(state, actions, params)
    for _ in range(3):  # record steps 2, 3, 4; the last step (4 -> 5) ends the episode
        recorder.add(state)
        state, _ = core.step(state, actions, params)
    recording = recorder.finish()
    assert recording.start_step == 2
    assert recording.num_steps == 2
    assert state.t[1] == 0  # auto-reset: the next kick-off, not step 5
    with pytest.raises(RecordingError, match=r"at step 0.*expected step 5.*auto_reset=False"):
        recorder.add(state)
    with pytest.raises(RecordingError, match="nothing was recorded"):
        record_states([], params)


def test_an_11v11_match_file_is_compact(tmp_path) -> None:
    params = EnvParams.for_team_size(11)
    home, away = make_team("naive", params, HOME), make_team("teamwork", params, AWAY)
    path = record_match(params, home, away, seed=0).save(tmp_path / "match.npz")
    # Raw arrays: 401 frames x (22 x 2 + 22 + 2) float32 + 401 x 2 int32 = 112,280 bytes;
    # compressed about 97 kB (measured 96,712 with naive vs teamwork, seed 0).
    assert path.stat().st_size < 112_280


def _truncated(path, recording):
    path.write_bytes(path.read_bytes()[:200])
    return path


def _text(path, recording):
    path.write_text("positions,headings\n1,2\n")
    return path


def _npy(path, recording):
    np.save(path.with_suffix(".npy"), recording.pos)
    return path.with_suffix(".npy")


def _foreign(path, recording):
    np.savez(path, weights=np.zeros(3))
    return path


def _rewritten(**changes):
    """Rewrite the recording's entries with `changes`: arrays, or a function of the metadata."""

    def damage(path, recording):
        with np.load(path) as archive:
            entries = {key: archive[key] for key in archive.files}
        for key, value in changes.items():
            if callable(value):
                value = np.array(json.dumps(value(recording.metadata())))
            entries[key] = value
        np.savez(path, **entries)
        return path

    return damage


DAMAGES = {
    "truncated": (_truncated, "not an .npz archive"),
    "text": (_text, "not an .npz archive"),
    "npy": (_npy, "holds a single array"),
    "foreign": (_foreign, r"no \['meta', 'pos', 'heading', 'ball_pos', 'score'\]"),
    "tag": (
        _rewritten(meta=lambda m: {**m, "format": "something-else"}),
        "no 'football-marl/match-recording' format tag",
    ),
    "version": (
        _rewritten(meta=lambda m: {**m, "version": VERSION + 1}),
        "version 2; this code reads versions 1..1",
    ),
    "params": (
        _rewritten(meta=lambda m: {**m, "params": {**m["params"], "gravity": 9.8}}),
        "damaged recording metadata.*gravity",
    ),
    "json": (_rewritten(meta=np.array("{not json")), "damaged recording metadata"),
    "shape": (_rewritten(pos=np.zeros((31, 4, 2))), r"pos has shape \(31, 4, 2\)"),
    "objects": (_rewritten(pos=np.array([{"x": 1}], dtype=object)), "not an .npz archive"),
}


@pytest.mark.parametrize("damage", list(DAMAGES))
def test_damaged_or_foreign_files_raise_a_recording_error(tmp_path, damage) -> None:
    recording = record_match(PARAMS, *bots(), seed=0)
    make_damage, message = DAMAGES[damage]
    path = make_damage(recording.save(tmp_path / "match.npz"), recording)
    with pytest.raises(RecordingError, match=message) as info:
        MatchRecording.load(path)
    assert isinstance(info.value, ValueError)


def test_a_missing_file_is_not_a_damaged_one(tmp_path) -> None:
    with pytest.raises(FileNotFoundError):
        MatchRecording.load(tmp_path / "absent.npz")


def test_the_file_is_an_npz_with_a_json_header(tmp_path) -> None:
    path = hand_made([[0, 0], [1, 0]]).save(tmp_path / "m.npz")
    with zipfile.ZipFile(path) as archive:
        assert sorted(archive.namelist()) == [
            "ball_pos.npy",
            "heading.npy",
            "meta.npy",
            "pos.npy",
            "score.npy",
        ]
    with np.load(path, allow_pickle=False) as archive:
        meta = json.loads(str(archive["meta"]))
    assert meta["version"] == VERSION
    assert meta["team_names"] == ["blue", "red"]
    assert meta["params"]["team_sizes"] == [2, 3]
    assert (meta["seed"], meta["num_games"], meta["game"], meta["start_step"]) == (9, 1, 0, 0)
