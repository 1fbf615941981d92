"""Numba's on-disk cache of football_env's kernels, kept in step with all of their sources.

Numba checks a cached kernel against the one source file that defines it, not against the
files of the kernels it calls and inlines: `observe_kernels.step_observe_kernel`, compiled
with one version of `server_kernels`, would go on running that version after an update that
changes only `server_kernels.py`. So when `football_env` is imported, before any kernel
compiles, `refresh` compares a digest of every kernel module's source with the one stamped
in the cache folder and, when they differ (or there is no stamp), deletes the cached kernels
of those modules there; the next call compiles them afresh (seconds) and they are cached
again.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

STAMP = "football_env-kernels.sha256"  # in the cache folder, beside numba's files


def digest(sources: Sequence[Path]) -> str:
    """One SHA-256 over the contents of `sources`, in order."""
    sha = hashlib.sha256()
    for source in sources:
        sha.update(source.read_bytes())
    return sha.hexdigest()


def refresh(sources: Sequence[Path], folder: Path) -> int:
    """Delete the cached kernels of the modules `sources` (numba's `<module>.*.nbi` and
    `.nbc` files in `folder`) unless `folder`'s stamp matches their digest; then stamp it.

    Returns how many files were deleted. A folder that cannot be written is left alone (numba
    then compiles without caching there anyway)."""
    stamp, current = folder / STAMP, digest(sources)
    try:
        if stamp.read_text() == current:
            return 0
    except OSError:
        pass  # no stamp yet: what is cached may be from any version
    removed = 0
    try:
        for source in sources:
            for path in folder.glob(f"{source.stem}.*.nb[ic]"):
                path.unlink(missing_ok=True)
                removed += 1
        stamp.write_text(current)
    except OSError:
        pass  # a read-only cache folder: nothing more to do there
    return removed


def refresh_football_env() -> int:
    """`refresh` for football_env's kernel modules in the folder numba caches them in."""
    from football_env import kernels, observe_kernels, server_kernels

    modules = (kernels, server_kernels, observe_kernels)
    cache = getattr(kernels.step_kernel, "_cache", None)  # numba's FunctionCache
    folder = getattr(cache, "cache_path", None)
    if folder is None:  # caching off, or a numba without this attribute
        return 0
    return refresh([Path(str(module.__file__)) for module in modules], Path(folder))
