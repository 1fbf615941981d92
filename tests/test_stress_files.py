"""`benchmarks/stress_tests.py` runs every test file that uses the shared Ray cluster."""

from __future__ import annotations

import runpy
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_stress_run_names_every_test_file_that_uses_ray() -> None:
    files = runpy.run_path(str(ROOT / "benchmarks" / "stress_tests.py"))["RAY_TEST_FILES"]
    assert all((ROOT / name).is_file() for name in files)
    using = {
        path.relative_to(ROOT).as_posix()
        for path in (ROOT / "tests").rglob("test_*.py")
        if path != Path(__file__).resolve()
        and ("ray_cluster" in path.read_text() or "import ray\n" in path.read_text())
    }
    assert using <= set(files), sorted(using - set(files))
