"""Every mappo test module runs torch on one thread: the networks under test are small, and
one thread is both the fastest for them and what rollout workers use (`torch.set_num_threads(1)`
in each Ray actor). `cut_short` stands in for a server fault on football_env's games;
`script_report` runs a test file as a script (the tests that need a Ray cluster of their own)."""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Callable, Iterator
from typing import Any, cast

import numpy as np
import pytest
import torch
from subprocesses import HANG_S, run_guarded

from football_env.vector_env import VecStep, VectorFootballEnv


class CutShort:
    """A `VectorFootballEnv` whose game 0 breaks off at step `at` after a reset (counting
    from 1), as a game whose server died does in `RCSSVectorEnv`: done and truncated.
    `times`: how many episodes it happens in (None: every one)."""

    def __init__(self, env: VectorFootballEnv, *, at: int, times: int | None = None) -> None:
        self.env, self.at, self.times, self.steps = env, at, times, 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.env, name)

    def reset(self, seed: int | None = None) -> VecStep:
        self.steps = 0
        return self.env.reset(seed=seed)

    def step(self, home: np.ndarray, away: np.ndarray) -> VecStep:
        out = self.env.step(home, away)
        self.steps += 1
        if self.steps != self.at or self.times == 0:
            return out
        if self.times is not None:
            self.times -= 1
        done, truncated = out.done.copy(), out.truncated.copy()
        done[0] = truncated[0] = True
        return dataclasses.replace(out, done=done, truncated=truncated)


@pytest.fixture
def script_report() -> Callable[..., dict[str, Any]]:
    """`script_report(script, *args, timeout=HANG_S)`: run a test file as a script (a Ray
    cluster of its own) and return the JSON report its last line prints (its stderr's end if
    it fails; the end of its output if it runs out of time, `subprocesses.run_guarded`)."""

    def run(script: str, *args: str, timeout: float = HANG_S) -> dict[str, Any]:
        done = run_guarded([sys.executable, script, *args], timeout=timeout, check=False)
        assert done.returncode == 0, done.stderr[-4000:]
        return cast(dict[str, Any], json.loads(done.stdout.strip().splitlines()[-1]))

    return run


@pytest.fixture
def cut_short() -> type[CutShort]:
    return CutShort


@pytest.fixture(autouse=True, scope="module")
def one_thread() -> Iterator[None]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture
def faulty_games(monkeypatch: pytest.MonkeyPatch) -> Any:
    """`faulty_games(batches)`: the first `batches` batches of games that evaluations and
    tournaments play (`mappo.evaluation.games.make_vector_env`) lose game 0 to a server
    fault at step 5; later batches run clean."""
    from mappo.evaluation import games

    real = games.make_vector_env

    def install(batches: int) -> None:
        left = [batches]

        def make(*args: Any, **kwargs: Any) -> Any:
            env = real(*args, **kwargs)
            left[0] -= 1
            return CutShort(env, at=5) if left[0] >= 0 else env

        monkeypatch.setattr(games, "make_vector_env", make)

    return install
