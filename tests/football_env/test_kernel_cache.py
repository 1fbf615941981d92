"""The kernel cache follows every kernel module's source (`football_env.kernel_cache`)."""

from __future__ import annotations

from pathlib import Path

import numba

from football_env import kernel_cache, kernels, observe_kernels, server_kernels
from football_env.kernel_cache import STAMP, refresh


def cache_files(folder: Path, *modules: str) -> list[Path]:
    files = []
    for module in modules:
        for name in (f"{module}.f-12.py311.nbi", f"{module}.f-12.py311.1.nbc"):
            (folder / name).write_bytes(b"cached")
            files.append(folder / name)
    return files


def test_a_change_to_any_kernel_source_drops_every_kernel_modules_cache(tmp_path):
    sources = [tmp_path / "kernels.py", tmp_path / "observe_kernels.py"]
    for source in sources:
        source.write_text("# v1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    other = cache_files(cache, "teams")  # not a kernel module: always kept

    stale = cache_files(cache, "kernels", "observe_kernels")
    assert refresh(sources, cache) == 4  # no stamp yet: the cache may be from any version
    assert not any(path.exists() for path in stale)
    assert (cache / STAMP).read_text() == kernel_cache.digest(sources)

    fresh = cache_files(cache, "kernels", "observe_kernels")
    assert refresh(sources, cache) == 0  # the same sources: the cache stays
    assert all(path.exists() for path in fresh)

    sources[0].write_text("# v2\n")  # one module changes: the other's kernels may inline it
    assert refresh(sources, cache) == 4
    assert not any(path.exists() for path in fresh)
    assert all(path.exists() for path in other)


def test_a_folder_that_cannot_be_stamped_is_left_as_it_is(tmp_path):
    source = tmp_path / "kernels.py"
    source.write_text("# v1\n")
    assert refresh([source], tmp_path / "missing") == 0


def test_football_env_stamps_the_folder_numba_caches_its_kernels_in():
    folder = Path(kernels.step_kernel._cache.cache_path)
    sources = [Path(str(m.__file__)) for m in (kernels, server_kernels, observe_kernels)]
    assert isinstance(kernels.step_kernel, numba.core.registry.CPUDispatcher)
    assert (folder / STAMP).read_text() == kernel_cache.digest(sources)
