"""Checkpoint files: atomic writes, the last K kept, safe and strict loading.

A checkpoint is a dict of tensors, numbers, strings and containers, saved with `torch.save` and
loaded with `weights_only=True` (no pickled code runs). It carries a format tag, so a foreign
or corrupt file fails with a clear `CheckpointError` instead of a stack trace, and a write never
replaces a good file with a partial one (write to a temporary file, fsync, rename).
"""

from __future__ import annotations

import logging
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from football_env.params import EnvParams
from mappo.config.learning import NetworkConfig
from mappo.networks.policy import Policy

log = logging.getLogger(__name__)

FORMAT = "football-marl/checkpoint"
FORMAT_VERSION = 1
CONFIG_KEY = "config"  # the resolved run config (plain containers), when the runner has one
_NAME = re.compile(r"^checkpoint_(\d{8})\.pt$")


class CheckpointError(ValueError):
    """A checkpoint file that cannot be used (missing, corrupt, foreign or too new)."""


def checkpoint_name(iteration: int) -> str:
    return f"checkpoint_{iteration:08d}.pt"


def save_checkpoint(
    directory: str | Path, iteration: int, payload: dict[str, Any], *, keep: int = 3
) -> Path:
    """Write `payload` as `directory/checkpoint_<iteration>.pt` atomically; keep the last `keep`."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / checkpoint_name(iteration)
    content = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "iteration": iteration,
        **payload,
    }
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp_", suffix=".pt")
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(content, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    # Keep the file just written and the newest `keep - 1` others (by iteration).
    others = [p for p in list_checkpoints(directory) if p != path]
    for old in others[: max(len(others) - (keep - 1), 0)] if keep > 0 else []:
        old.unlink(missing_ok=True)
    return path


def with_config(payload: dict[str, Any], config: dict[str, Any] | None) -> dict[str, Any]:
    """`payload` plus the resolved run config under `CONFIG_KEY` (unchanged without one)."""
    return payload if config is None else {**payload, CONFIG_KEY: config}


RUN_DEFINING = ("env", "network", "opponent")  # a resumed run keeps these as they were


def resume_conflicts(content: dict[str, Any], config: dict[str, Any]) -> list[str]:
    """Where `config` (a command's resolved config) differs from the run config saved in
    `content` in the sections that define the run (`RUN_DEFINING`: the weights fit only
    their network; the league, its opponent scheme), as `key: saved -> new`, dotted.
    Empty when they agree or the checkpoint has no config (nothing to compare)."""
    saved = content.get(CONFIG_KEY)
    if not isinstance(saved, dict):
        return []
    before = _flatten({k: saved.get(k) for k in RUN_DEFINING})
    after = _flatten({k: config.get(k) for k in RUN_DEFINING})
    return [
        f"{key}: {before.get(key)!r} -> {after.get(key)!r}"
        for key in sorted(before.keys() | after.keys())
        if before.get(key) != after.get(key)
    ]


def _flatten(tree: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(tree, dict):
        return {prefix: tree}
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        flat.update(_flatten(value, f"{prefix}.{key}" if prefix else str(key)))
    return flat


def list_checkpoints(directory: str | Path) -> list[Path]:
    """Checkpoint files in `directory`, oldest first."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    return sorted(p for p in directory.iterdir() if _NAME.match(p.name))


def latest_checkpoint(directory: str | Path) -> Path | None:
    found = list_checkpoints(directory)
    return found[-1] if found else None


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load and check a checkpoint file, or the newest intact one in a directory (a newer
    file that does not load is passed over with one warning: a run killed while its disk
    filled, say)."""
    path = Path(path)
    if not path.is_dir():
        return _load_file(path)
    found = list_checkpoints(path)
    if not found:
        raise CheckpointError(f"no checkpoint_*.pt files in {path}")
    damaged: list[CheckpointError] = []
    for candidate in reversed(found):
        try:
            content = _load_file(candidate)
        except CheckpointError as error:
            damaged.append(error)
            continue
        if damaged:
            log.warning(
                "%s: the newest checkpoint that loads is %s; passed over %s (%s)",
                path,
                candidate.name,
                ", ".join(p.name for p in found[len(found) - len(damaged) :]),
                str(damaged[0]).splitlines()[0],
            )
        return content
    raise CheckpointError(f"no checkpoint in {path} loads: {str(damaged[0]).splitlines()[0]}")


def checkpoint_file(path: str | Path, content: dict[str, Any]) -> Path:
    """The file `load_checkpoint(path)` read `content` from."""
    path = Path(path)
    return path / checkpoint_name(int(content["iteration"])) if path.is_dir() else path


def _load_file(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        content = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises many types for corrupt or foreign files
        raise CheckpointError(f"{path} is not a readable checkpoint: {error}") from error
    if not isinstance(content, dict) or content.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a {FORMAT} file")
    if content.get("format_version", 0) > FORMAT_VERSION:
        raise CheckpointError(
            f"{path} has format version {content['format_version']}, this code reads "
            f"up to {FORMAT_VERSION}"
        )
    return content


@dataclass(frozen=True)
class TrainedPolicy:
    """A policy restored from a training checkpoint, with what it was trained on."""

    policy: Policy  # in eval mode, on the CPU
    network: NetworkConfig
    env: EnvParams | None  # the training env; None when the checkpoint has no run config
    iteration: int
    path: Path


def load_policy(path: str | Path) -> TrainedPolicy:
    """The learner's policy from a checkpoint file (or the newest one in a folder).

    The network sizes come from the run config saved in the checkpoint (`CONFIG_KEY`);
    a checkpoint without one, or with weights that do not fit it, raises `CheckpointError`.
    """
    path = Path(path)
    content = load_checkpoint(path)
    source = checkpoint_file(path, content)
    config = content.get(CONFIG_KEY)
    if not isinstance(config, dict) or not isinstance(config.get("network"), dict):
        raise CheckpointError(
            f"{source} has no run config with a `network` section; it was not written by "
            "mappo.train (or predates configs in checkpoints), so its network sizes are unknown"
        )
    try:
        weights = content["learner"]["policy"]
        # the action head's size is the simulator's (`action_mode`), not a network key
        sizes = {**config["network"], "action_size": int(weights["mean_head.weight"].shape[0])}
        network = NetworkConfig(**sizes)
        env_values = config.get("env")
        env = None
        if isinstance(env_values, dict):
            kwargs: dict[str, Any] = {
                k: tuple(v) if isinstance(v, list) else v for k, v in env_values.items()
            }
            env = EnvParams(**kwargs)
        policy = Policy(network)
        policy.load_state_dict(weights)
    except (KeyError, TypeError, ValueError, RuntimeError) as error:
        raise CheckpointError(f"{source}: policy cannot be restored: {error}") from error
    policy.eval()
    return TrainedPolicy(
        policy=policy,
        network=network,
        env=env,
        iteration=int(content.get("iteration", 0)),
        path=source,
    )


def to_tensors(tree: Any) -> Any:
    """`tree` with every numpy array replaced by a tensor (a copy), so that it loads with
    `weights_only=True`; dicts, lists and tuples are walked, other leaves kept. uint64
    arrays become int64 tensors of the same bits (torch cannot pickle uint64 tensors, which
    Ray needs); the reader views them back as its own dtype (`VectorFootballEnv` does)."""
    if isinstance(tree, np.ndarray):
        array = tree.view(np.int64) if tree.dtype == np.uint64 else tree
        return torch.from_numpy(array.copy())
    if isinstance(tree, dict):
        return {k: to_tensors(v) for k, v in tree.items()}
    if isinstance(tree, list | tuple):
        return type(tree)(to_tensors(v) for v in tree)
    return tree


def to_arrays(tree: Any) -> Any:
    """The inverse of `to_tensors`: every tensor back to a numpy array (a copy)."""
    if isinstance(tree, torch.Tensor):
        return tree.numpy().copy()
    if isinstance(tree, dict):
        return {k: to_arrays(v) for k, v in tree.items()}
    if isinstance(tree, list | tuple):
        return type(tree)(to_arrays(v) for v in tree)
    return tree
