"""Checkpoint files: round trips through the strict loader, keep-last-K, atomic writes, and
clear `CheckpointError`s for missing, corrupt, foreign and too-new files."""

from __future__ import annotations

import argparse
import dataclasses
import logging
from pathlib import Path

import pytest
import torch
from specs import small_spec

from mappo.algorithm.learner import Learner
from mappo.config.learning import NetworkConfig
from mappo.loop import checkpoint as C
from mappo.loop.checkpoint import (
    CheckpointError,
    checkpoint_file,
    checkpoint_name,
    latest_checkpoint,
    list_checkpoints,
    load_checkpoint,
    save_checkpoint,
)


def payload(value: float = 1.0) -> dict:
    """Tensors, numbers, strings, None and containers: what learner and league states hold."""
    return {
        "weights": {"w": torch.full((2, 3), value), "b": torch.arange(3)},
        "version": 7,
        "name": "bot_naive",
        "window": [1.0, 0.5, 0.0],
        "maybe": None,
        "generator": torch.Generator().manual_seed(3).get_state(),
    }


def assert_payload_equal(loaded: dict, expected: dict) -> None:
    assert torch.equal(loaded["weights"]["w"], expected["weights"]["w"])
    assert torch.equal(loaded["weights"]["b"], expected["weights"]["b"])
    assert torch.equal(loaded["generator"], expected["generator"])
    for key in ("version", "name", "window", "maybe"):
        assert loaded[key] == expected[key]


def test_round_trip_through_a_file(tmp_path: Path) -> None:
    path = save_checkpoint(tmp_path, 12, payload())
    assert path == tmp_path / "checkpoint_00000012.pt" == tmp_path / checkpoint_name(12)
    loaded = load_checkpoint(path)
    assert_payload_equal(loaded, payload())
    assert (loaded["format"], loaded["format_version"], loaded["iteration"]) == (
        C.FORMAT,
        C.FORMAT_VERSION,
        12,
    )
    # a plain strict torch.load reads it too: no pickled code in the file
    raw = torch.load(path, weights_only=True)
    assert raw["iteration"] == 12
    # nothing but the checkpoint is left in the directory (the temporary file was renamed)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


def test_a_learner_state_round_trips(tmp_path: Path) -> None:
    network = NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8)
    learner = Learner(small_spec(network=network), device="cpu")
    save_checkpoint(tmp_path, 0, {"learner": learner.state_dict()})
    state = load_checkpoint(tmp_path)["learner"]
    for key, value in learner.policy.state_dict().items():
        assert torch.equal(state["policy"][key], value)
    assert torch.equal(state["generator"], learner.generator.get_state())


def test_keep_last_k(tmp_path: Path) -> None:
    for iteration in (1, 2, 3, 9, 10):  # 9 < 10 sorts by number, not by text
        save_checkpoint(tmp_path, iteration, payload(iteration), keep=2)
    assert [p.name for p in list_checkpoints(tmp_path)] == [
        checkpoint_name(9),
        checkpoint_name(10),
    ]
    assert latest_checkpoint(tmp_path) == tmp_path / checkpoint_name(10)
    assert load_checkpoint(tmp_path)["iteration"] == 10  # a directory loads its newest
    assert load_checkpoint(tmp_path / checkpoint_name(9))["weights"]["w"][0, 0] == 9


def test_listing_ignores_other_files(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("hello")
    (tmp_path / "checkpoint_12.pt").write_bytes(b"not eight digits")
    (tmp_path / ".tmp_abc.pt").write_bytes(b"a dead temporary file")
    save_checkpoint(tmp_path, 3, payload())
    assert list_checkpoints(tmp_path) == [tmp_path / checkpoint_name(3)]
    assert list_checkpoints(tmp_path / "missing") == []
    assert latest_checkpoint(tmp_path / "missing") is None


def write_bad(path: Path, kind: str, good: Path) -> None:
    if kind == "truncated":
        data = good.read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif kind == "random bytes":
        path.write_bytes(bytes(range(256)) * 8)
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "foreign dict":
        torch.save({"x": 1}, path)
    elif kind == "foreign tensor":
        torch.save(torch.zeros(3), path)
    elif kind == "pickled object":  # not loadable with weights_only=True
        torch.save({"format": C.FORMAT, "args": argparse.Namespace(a=1)}, path)
    else:
        raise AssertionError(kind)


@pytest.mark.parametrize(
    ("kind", "message"),
    [
        ("truncated", "not a readable checkpoint"),
        ("random bytes", "not a readable checkpoint"),
        ("empty", "not a readable checkpoint"),
        ("foreign dict", "is not a football-marl/checkpoint file"),
        ("foreign tensor", "is not a football-marl/checkpoint file"),
        ("pickled object", "not a readable checkpoint"),
    ],
)
def test_bad_files_raise_a_clear_error_and_leave_good_files_alone(
    tmp_path: Path, kind: str, message: str, caplog: pytest.LogCaptureFixture
) -> None:
    good = save_checkpoint(tmp_path, 1, payload())
    good_bytes = good.read_bytes()
    bad = tmp_path / checkpoint_name(2)
    write_bad(bad, kind, good)
    with pytest.raises(CheckpointError, match=message) as error:
        load_checkpoint(bad)
    assert str(bad) in str(error.value)
    # the newest file in the directory is the bad one: the folder falls back to the newest
    # that loads, with one warning line naming both
    with caplog.at_level(logging.WARNING, logger="mappo.loop.checkpoint"):
        assert_payload_equal(load_checkpoint(tmp_path), payload())
    (warning,) = [r.getMessage() for r in caplog.records]
    assert "\n" not in warning
    assert checkpoint_name(1) in warning
    assert checkpoint_name(2) in warning
    assert checkpoint_file(tmp_path, load_checkpoint(tmp_path)) == good
    good.unlink()  # nothing left that loads: the error of the newest
    with pytest.raises(CheckpointError, match=f"no checkpoint in {tmp_path} loads: .*{message}"):
        load_checkpoint(tmp_path)
    good.write_bytes(good_bytes)
    assert good.read_bytes() == good_bytes
    assert_payload_equal(load_checkpoint(good), payload())
    assert isinstance(error.value, ValueError)  # CheckpointError is a ValueError


def test_a_newer_format_version_is_refused(tmp_path: Path) -> None:
    path = tmp_path / checkpoint_name(1)
    torch.save({"format": C.FORMAT, "format_version": C.FORMAT_VERSION + 1}, path)
    with pytest.raises(CheckpointError, match=f"format version {C.FORMAT_VERSION + 1}"):
        load_checkpoint(path)


def test_missing_files_and_empty_directories(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="does not exist"):
        load_checkpoint(tmp_path / checkpoint_name(5))
    with pytest.raises(CheckpointError, match="no checkpoint_"):
        load_checkpoint(tmp_path)


def test_a_failed_write_keeps_the_previous_file(tmp_path: Path, monkeypatch) -> None:
    """Writing goes to a temporary file that is renamed only when complete."""
    path = save_checkpoint(tmp_path, 4, payload(1.0))
    original = path.read_bytes()

    def fail_half_way(obj, f) -> None:
        f.write(b"half a checkpoint")
        raise OSError("disk full")

    monkeypatch.setattr(C.torch, "save", fail_half_way)
    with pytest.raises(OSError, match="disk full"):
        save_checkpoint(tmp_path, 4, payload(2.0))
    assert path.read_bytes() == original
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary file left


def test_the_file_just_written_is_never_pruned(tmp_path: Path) -> None:
    for iteration in (5, 6, 7):
        save_checkpoint(tmp_path, iteration, payload(), keep=3)
    path = save_checkpoint(tmp_path, 3, payload(), keep=3)
    assert path.is_file()


def test_load_policy_restores_the_learners_policy_with_its_network_sizes(tmp_path: Path) -> None:
    network = NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8)
    learner = Learner(small_spec(network=network), device="cpu")
    config = {"network": dataclasses.asdict(network), "env": {"team_sizes": [2, 2]}}
    save_checkpoint(tmp_path, 5, C.with_config({"learner": learner.state_dict()}, config))
    trained = C.load_policy(tmp_path)
    assert trained.network == network
    assert trained.env is not None
    assert trained.env.team_sizes == (2, 2)  # list -> tuple
    assert (trained.iteration, trained.path) == (5, tmp_path / checkpoint_name(5))
    assert not trained.policy.training
    for key, value in learner.policy.state_dict().items():
        assert torch.equal(trained.policy.state_dict()[key], value)


def test_load_policy_refuses_checkpoints_it_cannot_rebuild(tmp_path: Path) -> None:
    small = NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8)
    learner = Learner(small_spec(network=small), device="cpu")
    save_checkpoint(tmp_path / "bare", 1, {"learner": learner.state_dict()})
    with pytest.raises(CheckpointError, match="no run config with a `network` section"):
        C.load_policy(tmp_path / "bare")
    wrong = {"network": dataclasses.asdict(NetworkConfig())}  # default sizes, not the saved ones
    save_checkpoint(tmp_path / "wrong", 1, C.with_config({"learner": learner.state_dict()}, wrong))
    with pytest.raises(CheckpointError, match="policy cannot be restored"):
        C.load_policy(tmp_path / "wrong")
