"""Helpers that keep the schemes' state dicts plain (tensors, numbers, strings, lists, dicts).

Everything a scheme saves goes through these, so that `torch.save(scheme.state_dict(), f)` can
be read back with `torch.load(f, weights_only=True)`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import torch

from league.core import StateDict, Weights

_PCG64 = "PCG64"


def make_rng(seed: int) -> np.random.Generator:
    """The generator every scheme owns: PCG64 seeded with `seed`."""
    return np.random.Generator(np.random.PCG64(seed))


def rng_state(rng: np.random.Generator) -> StateDict:
    """The bit generator's state with its 128-bit integers as decimal strings."""
    state = rng.bit_generator.state
    if state["bit_generator"] != _PCG64:
        raise TypeError(f"only {_PCG64} generators are saved, got {state['bit_generator']}")
    return {
        "bit_generator": _PCG64,
        "state": {key: str(value) for key, value in state["state"].items()},
        "has_uint32": int(state["has_uint32"]),
        "uinteger": int(state["uinteger"]),
    }


def set_rng_state(rng: np.random.Generator, state: Mapping[str, Any]) -> None:
    """Restores a `rng_state()` into `rng` in place."""
    if state["bit_generator"] != _PCG64 or not isinstance(rng.bit_generator, np.random.PCG64):
        raise TypeError(f"only {_PCG64} generator states load, got {state['bit_generator']}")
    rng.bit_generator.state = {
        "bit_generator": _PCG64,
        "state": {"state": int(state["state"]["state"]), "inc": int(state["state"]["inc"])},
        "has_uint32": int(state["has_uint32"]),
        "uinteger": int(state["uinteger"]),
    }


def clone_weights(weights: Mapping[str, torch.Tensor]) -> Weights:
    """A detached CPU copy of a state dict (the learner keeps changing its own tensors)."""
    return {key: value.detach().to("cpu", copy=True) for key, value in weights.items()}


def new_window(window: int, outcomes: Iterable[float] = ()) -> deque[float]:
    """The learner's last `window` outcomes against one opponent, oldest first."""
    return deque((float(x) for x in outcomes), maxlen=window)


def check_keys(state: Mapping[str, Any], expected: Iterable[str], owner: str) -> None:
    """Raises a clear error when a state dict does not have exactly the `expected` keys."""
    expected = set(expected)
    if set(state) != expected:
        raise KeyError(f"{owner} state dict has keys {sorted(state)}, expected {sorted(expected)}")
