"""Moving observation dicts between numpy (the simulator) and torch (the networks)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch


def to_torch(
    arrays: Mapping[str, np.ndarray], *, device: torch.device | str | None = None
) -> dict[str, torch.Tensor]:
    """Each array as a float32 tensor on `device` (no copy for float32 arrays on the CPU)."""
    return {
        key: torch.as_tensor(value, dtype=torch.float32, device=device)
        for key, value in arrays.items()
    }


def merge_leading(tensors: Mapping[str, torch.Tensor], *, dims: int) -> dict[str, torch.Tensor]:
    """Flatten the first `dims` axes of every tensor into one, e.g. `[B, N, ...] -> [B·N, ...]`.

    The order is row-major: row b·N + i of the result is `[b, i]` of the input.
    """
    return {key: value.flatten(0, dims - 1) for key, value in tensors.items()}
