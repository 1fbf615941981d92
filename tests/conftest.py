"""Fixtures shared by the whole suite.

`ray_cluster`: ONE local Ray cluster for every test that uses Ray (starting one costs seconds),
started on first use and shut down at the end of the session. Tests that need a cluster of
their own (several simulated nodes) run it in a subprocess.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

RAY_TEST_CPUS = 4  # logical CPUs of the test cluster (the machine may have fewer cores)
RAY_TEST_OBJECT_STORE = 256 * 1024**2  # bytes; the machine is shared, the test data is small


@pytest.fixture(scope="session")
def ray_cluster() -> Iterator[dict[str, float]]:
    """The session's Ray instance; yields `ray.cluster_resources()`.

    A Ray instance that something else started in this process is used as it is and left
    running.
    """
    ray = pytest.importorskip("ray")
    started = not ray.is_initialized()
    if started:
        ray.init(
            address="local",  # a fresh cluster, even if another one runs on this machine
            num_cpus=RAY_TEST_CPUS,
            include_dashboard=False,
            object_store_memory=RAY_TEST_OBJECT_STORE,
        )
    try:
        yield ray.cluster_resources()
    finally:
        if started:
            ray.shutdown()
