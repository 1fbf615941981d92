"""wandb logging and reading an offline run back: what `WandbLogger` logs, `read_run` finds;
the reader follows the LevelDB block format (checked against a reference writer here)."""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from wandb.proto.wandb_internal_pb2 import Record  # type: ignore[attr-defined]

from football_env.replay.render import write_video
from mappo.logs import wandb_reader as R
from mappo.logs.wandb_logger import (
    LEAGUE_COLUMNS,
    LEAGUE_TABLE,
    VIDEO,
    WandbConfig,
    WandbLogger,
    league_table_rows,
)


@pytest.fixture(autouse=True)
def _restore_wandb_env(monkeypatch):
    # WandbLogger points WANDB_DATA_DIR at its run; put the variable back after each test.
    monkeypatch.setenv("WANDB_DATA_DIR", "unset-by-test")
    monkeypatch.setenv("WANDB_SILENT", "true")


def test_an_offline_run_is_read_back(tmp_path):
    run_config = {"name": "t", "ppo": {"clip": 0.1, "epochs": 5}, "eval_opponents": ["naive"]}
    logger = WandbLogger(
        WandbConfig(mode="offline", table_every=2),
        name="t",
        run_config=run_config,
        out_dir=tmp_path,
    )
    league = {
        "league/win_rate/snapshot_10": 0.25,
        "league/p/snapshot_10": 0.1,
        "league/games/snapshot_10": 40.0,
    }
    for iteration in (1, 2, 3):
        logger.log({"losses/policy": -0.5 * iteration, "train/episodes": 8.0, **league}, iteration)
    logger.log({"eval/naive/score": 0.75}, 3)  # joins step 3
    video = tmp_path / "clip.mp4"
    write_video([np.zeros((16, 16, 3), np.uint8), np.full((16, 16, 3), 255, np.uint8)], video)
    logger.log_video(VIDEO, video, 3, caption="policy vs naive")
    run_dir = logger.run_dir
    logger.finish()

    assert run_dir is not None
    assert run_dir.parent == tmp_path / "wandb"
    assert run_dir.name.startswith("offline-run-")
    run = R.read_run(tmp_path)
    assert [row["_step"] for row in run.history] == [1, 2, 3]
    assert [row["losses/policy"] for row in run.history] == [-0.5, -1.0, -1.5]
    assert run.history[2]["eval/naive/score"] == 0.75
    assert "eval/naive/score" not in run.history[1]
    assert run.config == run_config

    # the league table every `table_every` iterations, stored as a table file of the run
    assert [LEAGUE_TABLE in row for row in run.history] == [False, True, False]
    table = run.history[1][LEAGUE_TABLE]
    assert table["_type"] == "table-file"
    assert table["nrows"] == 1
    content = json.loads((run_dir / "files" / table["path"]).read_text())
    assert content["columns"] == list(LEAGUE_COLUMNS)
    assert content["data"] == [["snapshot_10", 0.25, 0.1, 40]]

    clip = run.history[2][VIDEO]
    assert clip["_type"] == "video-file"
    assert clip["caption"] == "policy vs naive"
    assert (run_dir / "files" / clip["path"]).read_bytes() == video.read_bytes()


def test_the_logger_is_a_context_manager_that_marks_failures(tmp_path):
    def crash() -> None:
        with WandbLogger(WandbConfig(), name="t", run_config={}, out_dir=tmp_path) as logger:
            logger.log({"losses/value": 1.0}, 1)
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        crash()
    records = list(R.read_records(R.find_run_file(tmp_path)))
    exits = [r.exit for r in records if r.WhichOneof("record_type") == "exit"]
    assert [e.exit_code for e in exits] == [1]
    assert R.read_run(tmp_path).history[0]["losses/value"] == 1.0


def test_disabled_mode_writes_no_run(tmp_path):
    logger = WandbLogger(WandbConfig(mode="disabled"), name="t", run_config={}, out_dir=tmp_path)
    logger.log({"losses/policy": 1.0}, 1)
    logger.finish()
    assert logger.run_dir is None
    assert not (tmp_path / "wandb").exists()


def test_league_table_rows_pairs_win_rates_with_probabilities_and_games():
    metrics = {
        "league/win_rate/snapshot_20": 0.5,
        "league/win_rate/bot_naive": 0.8,
        "league/p/bot_naive": 0.6,
        "league/games/bot_naive": 12.0,
        "league/size": 2.0,
        "losses/policy": 0.1,
    }
    assert league_table_rows(metrics) == [
        ["bot_naive", 0.8, 0.6, 12],
        ["snapshot_20", 0.5, None, None],  # not sampled yet: no p, no games
    ]
    assert league_table_rows({"losses/policy": 0.1}) == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mode": "dryrun"}, r"WandbConfig\.mode must be one of \('offline', 'online'"),
        ({"project": ""}, r"WandbConfig\.project must be a non-empty string"),
        ({"table_every": -1}, r"WandbConfig\.table_every must be >= 0"),
        ({"video_every": -2}, r"WandbConfig\.video_every must be >= 0"),
        ({"video_every": 1.5}, r"WandbConfig\.video_every must be an int"),
    ],
)
def test_wandb_config_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        WandbConfig(**kwargs)


# -- the reader against a reference writer of the block format -----------------------------


def leveldb_log(records: list[bytes]) -> bytes:
    """The bytes a LevelDB log writer produces: header, records cut at 32 KiB blocks, zero
    padding where a block has fewer than 7 bytes left."""
    out = bytearray(R.FILE_HEADER)
    for data in records:
        first = True
        while True:
            left = R.BLOCK_SIZE - len(out) % R.BLOCK_SIZE
            if left < R.CHUNK_HEADER.size:
                out += bytes(left)
                continue
            n = min(len(data), left - R.CHUNK_HEADER.size)
            piece, data = data[:n], data[n:]
            kind = (R.FIRST if data else R.FULL) if first else (R.MIDDLE if data else R.LAST)
            out += struct.pack("<IHB", zlib.crc32(bytes([kind]) + piece), n, kind) + piece
            first = False
            if not data:
                break
    return bytes(out)


def history(step: int, **values: object) -> bytes:
    record = Record()
    for key, value in {**values, "_step": step}.items():
        item = record.history.item.add()
        item.nested_key.append(key)
        item.value_json = json.dumps(value)
    return record.SerializeToString()


def config(**values: object) -> bytes:
    record = Record()
    for key, value in values.items():
        item = record.run.config.update.add()
        item.key = key
        item.value_json = json.dumps(value)
    return record.SerializeToString()


def test_records_spanning_blocks_and_padded_block_ends_are_read(tmp_path):
    big = "x" * (3 * R.BLOCK_SIZE)
    records = [config(seed=3, ppo={"clip": 0.1}), history(1, **{"losses/policy": 0.5})]
    records.append(history(2, text=big))  # FIRST in block 0, MIDDLE in 1 and 2, LAST in 3
    # a record that ends 3 bytes before the end of block 3: those 3 bytes are zero padding
    room = R.BLOCK_SIZE - len(leveldb_log(records)) % R.BLOCK_SIZE - R.CHUNK_HEADER.size - 3
    base = len(history(3, pad=""))  # the pad's bytes, plus a few for longer length varints
    filler = next(
        record
        for n in range(room - base - 8, room - base + 1)
        if len(record := history(3, pad="y" * n)) == room
    )
    records.append(filler)
    records.append(history(4, **{"eval/naive/score": 1.0}))  # starts block 4
    data = leveldb_log(records)
    starts = [data[block * R.BLOCK_SIZE + 6] for block in (1, 2, 3, 4)]  # chunk types
    assert starts == [R.MIDDLE, R.MIDDLE, R.LAST, R.FULL]
    assert data[4 * R.BLOCK_SIZE - 3 : 4 * R.BLOCK_SIZE] == bytes(3)
    path = tmp_path / "run-test.wandb"
    path.write_bytes(data)

    run = R.read_run(path)
    assert run.config == {"seed": 3, "ppo": {"clip": 0.1}}
    assert [row["_step"] for row in run.history] == [1, 2, 3, 4]
    assert run.history[0]["losses/policy"] == 0.5
    assert run.history[1]["text"] == big
    assert run.history[3]["eval/naive/score"] == 1.0


def test_a_torn_last_record_ends_the_log(tmp_path):
    data = leveldb_log([history(1, a=1.0), history(2, a=2.0)])
    path = tmp_path / "run-torn.wandb"
    path.write_bytes(data[:-3])  # a run killed while writing
    assert [row["_step"] for row in R.read_run(path).history] == [1]


def test_a_corrupt_chunk_or_a_foreign_file_is_an_error(tmp_path):
    data = bytearray(leveldb_log([history(1, a=1.0)]))
    data[-1] ^= 0xFF
    path = tmp_path / "run-bad.wandb"
    path.write_bytes(bytes(data))
    with pytest.raises(R.WandbFileError, match="bad checksum in the chunk at byte 7"):
        R.read_run(path)
    path.write_bytes(b"SQLite format 3\x00")
    with pytest.raises(R.WandbFileError, match="does not start with the wandb log header"):
        R.read_run(path)


def test_find_run_file_wants_exactly_one_run(tmp_path):
    with pytest.raises(R.WandbFileError, match=r"expected one wandb run under .*, found 0"):
        R.find_run_file(tmp_path)
    for name in ("offline-run-a", "offline-run-b"):
        folder = tmp_path / "wandb" / name
        folder.mkdir(parents=True)
        (folder / f"run-{name[-1]}.wandb").write_bytes(R.FILE_HEADER)
    with pytest.raises(R.WandbFileError, match="found 2"):
        R.find_run_file(tmp_path)
    only = tmp_path / "wandb" / "offline-run-a"
    assert R.find_run_file(only) == only / "run-a.wandb"
    assert R.find_run_file(Path(only / "run-a.wandb")) == only / "run-a.wandb"
