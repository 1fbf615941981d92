"""Every mappo test module runs torch on one thread: the networks under test are small, and
one thread is both the fastest for them and what rollout workers use (`torch.set_num_threads(1)`
in each Ray actor)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import torch


@pytest.fixture(autouse=True, scope="module")
def one_thread() -> Iterator[None]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
