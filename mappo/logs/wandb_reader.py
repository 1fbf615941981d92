"""Read back what an offline wandb run recorded: its history rows and its config.

    run = read_run(out_dir)               # a job's output folder, a run folder or a .wandb file
    run.history[-1]["losses/policy"], run.config["ppo"]["clip"]

wandb (0.31) writes no summary or history JSON in offline mode; everything is in the run's
`run-<id>.wandb` file. That file is a LevelDB-style log: a 7-byte header (b":W&B", the magic
0xBEE1 little-endian, version 0), then records cut into 32 KiB blocks. Each chunk has a 7-byte
header, crc (4, little-endian) + length (2, little-endian) + type (1): FULL = 1 holds a whole
record, FIRST = 2, MIDDLE = 3, LAST = 4 hold pieces of one that spans blocks. A block's last
< 7 bytes are zero padding. The crc is CRC-32 (IEEE, `zlib.crc32`) of the type byte and the
data, unmasked. Each record is a `wandb.proto.wandb_internal_pb2.Record`.
"""

from __future__ import annotations

import json
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wandb.proto.wandb_internal_pb2 import Record  # type: ignore[attr-defined]

FILE_HEADER = b":W&B" + struct.pack("<HB", 0xBEE1, 0)
BLOCK_SIZE = 32 * 1024
CHUNK_HEADER = struct.Struct("<IHB")  # crc, length, type
FULL, FIRST, MIDDLE, LAST = 1, 2, 3, 4


class WandbFileError(ValueError):
    """A file that is not a wandb run log, or a corrupt one."""


@dataclass
class OfflineRun:
    history: list[dict[str, Any]] = field(default_factory=list)  # one row per logged step
    config: dict[str, Any] = field(default_factory=dict)


def read_records(path: str | Path) -> Iterator[Record]:
    """The records of a `.wandb` file, in order; a torn last record (a killed run) ends it."""
    data = Path(path).read_bytes()
    if not data.startswith(FILE_HEADER):
        raise WandbFileError(f"{path} does not start with the wandb log header")
    pos, pieces = len(FILE_HEADER), b""
    while pos + CHUNK_HEADER.size <= len(data):
        if BLOCK_SIZE - pos % BLOCK_SIZE < CHUNK_HEADER.size:  # zero padding to the block end
            pos += BLOCK_SIZE - pos % BLOCK_SIZE
            continue
        crc, length, kind = CHUNK_HEADER.unpack_from(data, pos)
        body = data[pos + CHUNK_HEADER.size : pos + CHUNK_HEADER.size + length]
        if kind == 0 or len(body) < length:  # preallocated zeros, or a write cut short
            return
        if zlib.crc32(bytes([kind]) + body) != crc:
            raise WandbFileError(f"{path}: bad checksum in the chunk at byte {pos}")
        pos += CHUNK_HEADER.size + length
        pieces = body if kind in (FULL, FIRST) else pieces + body
        if kind in (FULL, LAST):
            record = Record()
            record.ParseFromString(pieces)
            yield record


def read_run(path: str | Path) -> OfflineRun:
    """History rows (key -> value, `_step` included) and config (key -> value) of a run."""
    run = OfflineRun()
    for record in read_records(find_run_file(path)):
        kind = record.WhichOneof("record_type")
        if kind == "history":
            row: dict[str, Any] = {}
            for item in record.history.item:
                keys = [item.key] if item.key else list(item.nested_key)
                _set_nested(row, keys, _item_value(item))
            run.history.append(row)
        elif kind in ("run", "config"):
            update = record.run.config if kind == "run" else record.config
            for config_item in update.update:
                keys = [config_item.key] if config_item.key else list(config_item.nested_key)
                _set_nested(run.config, keys, json.loads(config_item.value_json))
            for config_item in update.remove:
                run.config.pop(config_item.key, None)
    run.config.pop("_wandb", None)
    return run


def find_run_file(path: str | Path) -> Path:
    """The `.wandb` file of `path`: the file itself, or the only one in or under a folder."""
    path = Path(path)
    if path.is_file():
        return path
    found = sorted(path.glob("run-*.wandb")) or sorted(path.glob("**/offline-run-*/run-*.wandb"))
    if len(found) != 1:
        raise WandbFileError(f"expected one wandb run under {path}, found {len(found)}")
    return found[0]


def _item_value(item: Any) -> Any:
    """A history item's value: the typed field when set (newer clients), else its JSON."""
    typed = item.WhichOneof("value")
    if typed is None:
        return json.loads(item.value_json)
    if typed == "json":
        return json.loads(item.json)
    return None if typed == "none" else getattr(item, typed)


def _set_nested(target: dict[str, Any], keys: list[str], value: Any) -> None:
    for key in keys[:-1]:
        target = target.setdefault(key, {})
    target[keys[-1]] = value
