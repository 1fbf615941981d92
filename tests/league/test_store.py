"""`SnapshotStore` and a League that keeps its snapshots in a folder: files written once, small
checkpoints that refer to them, bounded memory, and a resumed league that samples as before."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from league.config import LeagueConfig
from league.core import GameResult
from league.formulas import DRAW, LOSS, WIN
from league.snapshots import League
from league.store import SnapshotError, SnapshotStore

WIDTH = 25_000  # floats per snapshot: 100 kB, so sizes are easy to tell apart


def weights(value: float) -> dict[str, torch.Tensor]:
    return {"w": torch.full((WIDTH,), value), "b": torch.tensor([value])}


def saved_bytes(state: Any) -> int:
    buffer = io.BytesIO()
    torch.save(state, buffer)
    return buffer.tell()


def roundtrip(state: Any) -> Any:
    buffer = io.BytesIO()
    torch.save(state, buffer)
    buffer.seek(0)
    return torch.load(buffer, weights_only=True)


def test_a_memory_store_keeps_a_copy() -> None:
    store = SnapshotStore()
    original = weights(1.0)
    ref = store.put("snapshot_0", original)
    original["w"].add_(5.0)  # the learner keeps changing its own tensors
    assert torch.equal(store.get(ref)["w"], torch.full((WIDTH,), 1.0))


def test_a_folder_store_writes_each_snapshot_once_and_reads_it_back(tmp_path: Path) -> None:
    store = SnapshotStore(tmp_path / "snapshots", cache_size=2)
    refs = [store.put(f"snapshot_{i}", weights(float(i))) for i in range(5)]
    assert refs == [str((tmp_path / "snapshots" / f"snapshot_{i}.pt").resolve()) for i in range(5)]
    assert sorted(p.name for p in (tmp_path / "snapshots").iterdir()) == [
        f"snapshot_{i}.pt" for i in range(5)
    ]
    assert len(store._cache) == 2  # only the newest two stay in memory
    for i, ref in enumerate(refs):  # the older ones come back from their files
        assert torch.equal(store.get(ref)["w"], torch.full((WIDTH,), float(i)))
    assert len(store._cache) == 2
    other = SnapshotStore()  # any store reads a path reference
    assert torch.equal(other.get(refs[3])["b"], torch.tensor([3.0]))


def test_missing_and_damaged_files_are_named(tmp_path: Path) -> None:
    store = SnapshotStore(tmp_path, cache_size=0)
    ref = store.put("snapshot_0", weights(0.0))
    Path(ref).write_bytes(b"not a tensor file")
    with pytest.raises(SnapshotError, match=r"snapshot_0\.pt is not readable"):
        store.get(ref)
    Path(ref).unlink()
    with pytest.raises(SnapshotError, match=r"snapshot_0\.pt is missing"):
        store.check(ref)
    with pytest.raises(SnapshotError, match=r"snapshot_0\.pt is missing"):
        store.get(ref)


def play(league: League, iterations: range, rng: np.random.Generator) -> None:
    for it in iterations:
        league.on_learner_update(weights(float(it)), iteration=it)
        for _ in range(3):
            choice = league.sample()
            outcomes = list(rng.choice([LOSS, DRAW, WIN], size=4))
            league.record(
                [
                    GameResult(
                        opponent_id=choice.opponent_id,
                        outcome=o,
                        goals_for=0,
                        goals_against=0,
                        policy_version=it,
                    )
                    for o in outcomes
                ]
            )


CONFIG = LeagueConfig(snapshot_every=2, window=30, min_games=5, psi=2.0)


def test_a_folder_league_checkpoint_refers_to_files_and_stays_small(tmp_path: Path) -> None:
    in_memory = League(CONFIG, seed=3)
    in_folder = League(CONFIG, seed=3, snapshot_dir=tmp_path / "snapshots")
    for league in (in_memory, in_folder):
        play(league, range(40), np.random.default_rng(0))
    assert len(in_folder.member_ids) == 20
    assert len(list((tmp_path / "snapshots").glob("*.pt"))) == 20
    # the state holds 20 x 100 kB of weights in memory, 20 paths with a folder
    assert saved_bytes(in_memory.state_dict()) > 20 * 4 * WIDTH
    assert saved_bytes(in_folder.state_dict()) < 40_000
    assert in_folder.probabilities() == in_memory.probabilities()  # the same league otherwise
    for opponent_id in in_memory.member_ids:
        expected = in_memory.opponent_weights(opponent_id)
        if expected is not None:
            torch.testing.assert_close(in_folder.opponent_weights(opponent_id), expected)


def test_a_resumed_folder_league_samples_exactly_as_before(tmp_path: Path) -> None:
    league = League(CONFIG, seed=11, snapshot_dir=tmp_path / "run1")
    rng = np.random.default_rng(0)
    play(league, range(20), rng)
    # resume writes into a new run folder; the old snapshots are read from the first one
    restored = League(CONFIG, seed=999, snapshot_dir=tmp_path / "run2")
    restored.load_state_dict(roundtrip(league.state_dict()))
    assert restored.member_ids == league.member_ids
    assert restored.probabilities() == league.probabilities()
    assert [restored.sample() for _ in range(200)] == [league.sample() for _ in range(200)]
    for opponent_id in league.member_ids:
        original = league.opponent_weights(opponent_id)
        if original is not None:
            torch.testing.assert_close(restored.opponent_weights(opponent_id), original)
    # both go on alike; new snapshots land in the resumed run's folder
    for s in (league, restored):
        play(s, range(20, 24), np.random.default_rng(1))
    assert [restored.sample() for _ in range(200)] == [league.sample() for _ in range(200)]
    assert sorted(p.name for p in (tmp_path / "run2").iterdir()) == [
        "snapshot_20.pt",
        "snapshot_22.pt",
    ]


def test_an_in_memory_checkpoint_moves_into_a_folder_league(tmp_path: Path) -> None:
    league = League(CONFIG, seed=5)
    play(league, range(6), np.random.default_rng(0))
    moved = League(CONFIG, seed=5, snapshot_dir=tmp_path)
    moved.load_state_dict(roundtrip(league.state_dict()))
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "snapshot_0.pt",
        "snapshot_2.pt",
        "snapshot_4.pt",
    ]
    assert all(isinstance(m["weights"], str) for m in moved.state_dict()["members"])


def test_a_checkpoint_whose_snapshot_files_are_gone_fails_at_load(tmp_path: Path) -> None:
    league = League(CONFIG, seed=5, snapshot_dir=tmp_path / "run")
    play(league, range(4), np.random.default_rng(0))
    state = roundtrip(league.state_dict())
    (tmp_path / "run" / "snapshot_2.pt").unlink()
    with pytest.raises(SnapshotError, match=r"snapshot_2\.pt is missing"):
        League(CONFIG, seed=5).load_state_dict(state)
