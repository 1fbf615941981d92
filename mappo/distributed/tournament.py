"""A tournament's chunks as Ray tasks: `RayChunks`, the `dispatch` of `run_tournament`.

    dispatch = RayChunks(workers=8, address="auto")     # at most 8 tasks at a time
    result = run_tournament(contestants, params=params, games=500, batch=50, dispatch=dispatch)

`run_tournament` plays its chunks in its own process unless it is given a dispatch; this one
sends each chunk to a task of one CPU on the cluster `connect` joins or starts, each
contestant put in the object store once. Chunks are seeded by what they are, not by where
they run, so the result is the in-process one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import ray

from mappo.config.system import RaySystemConfig
from mappo.distributed.actors import as_task
from mappo.distributed.session import connect

Chunk = TypeVar("Chunk")


@dataclass(frozen=True)
class RayChunks:
    """Run `play(first, second, chunk, **kwargs)` for every chunk as Ray tasks."""

    workers: int  # tasks in flight at most
    address: str | None = None  # None: an embedded cluster; "auto" or "host:port": join one

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")

    def __call__(
        self,
        play: Callable[..., Any],
        chunks: Sequence[Chunk],
        contestants: Sequence[Any],
        *,
        pair: Callable[[Chunk], tuple[int, int]],
        done: Callable[[Chunk], object],
        **kwargs: Any,
    ) -> Iterator[tuple[Chunk, Any]]:
        """(chunk, what `play` returned) as tasks finish; `pair(chunk)` indexes the two
        contestants of a chunk, `done(chunk)` is called once its result was handed on."""
        started = connect(RaySystemConfig(address=self.address))
        try:
            task = as_task(play, num_cpus=1)
            teams = [ray.put(c) for c in contestants]
            waiting, running = list(chunks), dict[Any, Chunk]()
            while waiting or running:
                while waiting and len(running) < self.workers:
                    chunk = waiting.pop(0)
                    first, second = (teams[i] for i in pair(chunk))
                    running[task.remote(first, second, chunk, **kwargs)] = chunk
                finished, _ = ray.wait(list(running), num_returns=1)
                for ref in finished:
                    chunk = running.pop(ref)
                    yield chunk, ray.get(ref)
                    done(chunk)
        finally:
            if started:
                ray.shutdown()
