"""Where a league keeps its snapshots' weights: in memory, or written once to a folder.

    store = SnapshotStore(run_dir / "snapshots")    # None: in memory
    ref = store.put("snapshot_10", weights)          # what the league's state_dict keeps
    weights = store.get(ref)                         # read back (and cached) on demand

A league of the paper's kind keeps a snapshot every 10 updates and never drops one: after
10,000 updates 1,000 snapshots of the paper-size policy (1.4 MB each), 1.4 GB held in the
league and written into every checkpoint. With a folder, each snapshot is one file written
when it joins; the league holds its path, the checkpoint only the paths (a few bytes per
snapshot), and reading goes through a small LRU cache of the most recently served weights.

A reference is the weights themselves (in memory) or the file's absolute path (a folder),
so a resumed run, which writes into a new output folder, still finds the snapshots of the
run it continues. A missing or damaged file raises `SnapshotError` naming it.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from pathlib import Path

import torch

from league.checkpoint import clone_weights
from league.core import Weights

WeightsRef = Weights | str  # the weights, or the path of the file that holds them
DEFAULT_CACHE = 16  # weights kept in memory by a folder store (22 MB of the paper network)


class SnapshotError(ValueError):
    """A snapshot file that cannot be read back."""


class SnapshotStore:
    def __init__(self, folder: str | Path | None = None, *, cache_size: int = DEFAULT_CACHE):
        self.folder = None if folder is None else Path(folder).resolve()
        self.cache_size = cache_size
        self._cache: OrderedDict[str, Weights] = OrderedDict()  # path -> weights, LRU first

    def put(self, opponent_id: str, weights: Weights) -> WeightsRef:
        """Keep a copy of `weights` under `opponent_id`; returns its reference."""
        copy = clone_weights(weights)
        if self.folder is None:
            return copy
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / f"{opponent_id}.pt"
        partial = path.with_name(path.name + ".partial")
        torch.save(copy, partial)
        os.replace(partial, path)  # a file under its final name is always whole
        self._remember(str(path), copy)
        return str(path)

    def get(self, ref: WeightsRef) -> Weights:
        """The weights a reference names (never modify them: they are shared)."""
        if not isinstance(ref, str):
            return ref
        weights = self._cache.get(ref)
        if weights is None:
            weights = self._read(ref)
            self._remember(ref, weights)
        else:
            self._cache.move_to_end(ref)
        return weights

    def check(self, ref: WeightsRef) -> None:
        """Raise `SnapshotError` now if `ref` is a file that is not there (resume checks)."""
        if isinstance(ref, str) and not Path(ref).is_file():
            raise SnapshotError(f"league snapshot file {ref} is missing")

    @staticmethod
    def saved(ref: WeightsRef) -> WeightsRef:
        """The reference as a state dict holds it: a path, or a copy of the weights' dict."""
        return ref if isinstance(ref, str) else dict(ref)

    def _read(self, path: str) -> Weights:
        try:
            weights = torch.load(path, map_location="cpu", weights_only=True)
        except FileNotFoundError:
            raise SnapshotError(f"league snapshot file {path} is missing") from None
        except Exception as error:  # torch raises many types for damaged files
            raise SnapshotError(f"league snapshot file {path} is not readable: {error}") from None
        if not isinstance(weights, dict):
            raise SnapshotError(f"league snapshot file {path} holds no weights")
        return weights

    def _remember(self, path: str, weights: Weights) -> None:
        self._cache[path] = weights
        self._cache.move_to_end(path)
        while len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)
