"""The training loop both runners share: update, evaluate, checkpoint and log on one schedule,
within the wall-clock budget, and stop cleanly when asked.

    class LocalRunner(TrainingLoop):          # and RayRunner: the same loop over actors
        def _update(self, progress): ...      # one collect -> learn step, its metrics
        def _start_evaluation(self, games): ...
        def _finished_evaluations(self, *, wait): ...

    history = runner.run(iterations=1000)     # rows as logged; runner.final_evaluation

One row per update goes to `hooks.row(metrics, iteration)`, and then `hooks.update` is told
of the update (`Hooks`: what the caller does). An evaluation measures the policy of one
update (`Evaluation.iteration`) and is logged in the row of the update during which it
finished, with `eval/iteration` and `eval/seconds` naming the update it measured (a Ray
run's evaluations run beside the training; a local run's finish in their own update). The
last update's row always holds an evaluation of that update, the run's final evaluation
(`final_evaluation`): the one the schedule made, or one made then.

`Budget` keeps the wall-clock budget (`run.max_minutes`): no update starts that, with the
final evaluation after it, the budget cannot hold, and no in-training evaluation starts
that it cannot hold, both estimated from the slowest of the last few.

`run(stop=...)` stops after the update in progress when `stop()` says so (its checkpoint
written, no evaluation): `mappo.loop.interrupts` asks it on SIGINT and SIGTERM.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from league.store import SnapshotError
from mappo.config.spec import ExperimentSpec
from mappo.evaluation.games import EvalResult
from mappo.logs.metrics import EVAL_ITERATION, EVAL_SECONDS
from mappo.loop.checkpoint import CheckpointError, load_checkpoint, save_checkpoint, with_config

log = logging.getLogger(__name__)

LogFn = Callable[[dict[str, float], int], None]
WeightsFn = Callable[[], dict[str, Any]]


@dataclass(frozen=True)
class Hooks:
    """What the caller of a run does at the loop's moments (`mappo.train` hands these; the
    loop calls them, the caller never holds the runner for them):

        Hooks(row=logger.log)                       # every row: (metrics, iteration)
        Hooks(update=lambda iteration, weights: ...)  # after each update's row; `weights()`
                                                    # fetches that update's policy when asked
    """

    row: LogFn | None = None
    update: Callable[[int, WeightsFn], None] | None = None


NO_HOOKS = Hooks()


@dataclass(frozen=True)
class Evaluation:
    """The policy of update `iteration` (made at `seconds` on the run's clock) against each
    evaluation opponent, by label."""

    iteration: int
    seconds: float
    results: dict[str, EvalResult]

    def metrics(self) -> dict[str, float]:
        """`eval/<label>/*` of every opponent, and `eval/iteration`, `eval/seconds`."""
        metrics = {EVAL_ITERATION: float(self.iteration), EVAL_SECONDS: self.seconds}
        for label, result in self.results.items():
            metrics.update(result.as_metrics(label))
        return metrics


class Budget:
    """The run's wall-clock budget on its clock (`RunConfig.max_minutes`, None: none).

        budget = Budget(60, clock.seconds)
        budget.record("update", 4.2)          # after each update and each evaluation
        budget.holds("update", "evaluation")  # room for an update and then an evaluation?

    An estimate is the slowest of the last `memory` durations of its kind (0 before the
    first), so the first update always starts and a run ends within one slow step's margin
    of its budget. The budget is the run's, resumes included: a run resumed after 50 of its
    60 minutes trains 10 more.
    """

    def __init__(
        self, minutes: float | None, seconds: Callable[[], float], *, memory: int = 3
    ) -> None:
        self.minutes = minutes
        self.seconds = seconds
        self._durations: dict[str, deque[float]] = {}
        self._memory = memory

    def record(self, kind: str, seconds: float) -> None:
        self._durations.setdefault(kind, deque(maxlen=self._memory)).append(seconds)

    def estimate(self, kind: str) -> float:
        return max(self._durations.get(kind, ()), default=0.0)

    def holds(self, *kinds: str) -> bool:
        """Whether `kinds` run one after another from now would end within the budget."""
        if self.minutes is None:
            return True
        return self.seconds() + sum(map(self.estimate, kinds)) <= 60.0 * self.minutes


class RunClock:
    """Wall-clock seconds of a run over all the processes that ran it: a resumed run goes
    on from its checkpoint's count (`set`), so budgets and curves span the resumes.

        clock = RunClock()          # 0 now
        clock.seconds()             # seconds since, plus what was set
    """

    def __init__(self, *, now: Callable[[], float] = time.monotonic) -> None:
        self._now = now
        self._start = now()

    def seconds(self) -> float:
        return self._now() - self._start

    def set(self, seconds: float) -> None:
        """Continue from `seconds` (a checkpoint's count)."""
        self._start = self._now() - float(seconds)


def run_progress(
    version: int, iterations: int | None, seconds: float, max_minutes: float | None
) -> float:
    """The fraction of a run spent, in [0, 1]: by updates (`version` of `iterations`) or by
    wall clock (`seconds` of `max_minutes`), whichever is further on; 0 with neither bound.
    It drives the learning-rate schedule (`PPOConfig.lr_at`), so a resumed run, whose
    version and clock come from its checkpoint, goes on where it stopped.

        run_progress(50, 100, 600.0, 60.0)   # 0.5: half the updates, a sixth of the hour
    """
    spent = 0.0
    if iterations:
        spent = version / iterations
    if max_minutes:
        spent = max(spent, seconds / (60.0 * max_minutes))
    return min(spent, 1.0)


# the keys of a runner's checkpoint (`state_dict`), the same for both runners
LEARNER_KEY = "learner"  # `Learner.state_dict()`
LEAGUE_KEY = "league"  # `LeagueManager.state_dict()` (snapshots as file references)
WORKERS_KEY = "workers"  # the rollout workers' states, one per worker
CLOCK_KEY = "seconds"  # the run's wall-clock seconds so far (`RunClock`)


class Checkpointed(Protocol):
    """A runner as its `Checkpointer` sees it."""

    @property
    def version(self) -> int: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


class Checkpointer:
    """A runner's checkpoint files: `out_dir/checkpoints/checkpoint_<version>.pt` with the
    resolved run config (`config`), the newest `keep` kept; league snapshots under
    `out_dir/snapshots` (checkpoints refer to those files). Without `out_dir` nothing is
    written."""

    def __init__(
        self, out_dir: str | Path | None, *, keep: int, config: dict[str, Any] | None = None
    ) -> None:
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.keep = keep
        self.config = config  # the resolved run config, saved in every checkpoint

    @property
    def checkpoint_dir(self) -> Path | None:
        return self.out_dir / "checkpoints" if self.out_dir is not None else None

    @property
    def snapshot_dir(self) -> Path | None:
        """Where a league writes its snapshots."""
        return self.out_dir / "snapshots" if self.out_dir is not None else None

    def save(self, runner: Checkpointed) -> Path | None:
        """Write `runner.state_dict()` as the checkpoint of its version."""
        if self.checkpoint_dir is None:
            return None
        state = with_config(runner.state_dict(), self.config)
        return save_checkpoint(self.checkpoint_dir, runner.version, state, keep=self.keep)

    @staticmethod
    def resume(runner: Checkpointed, source: str | Path | Mapping[str, Any]) -> None:
        """`runner` continues from a checkpoint file, a directory (its newest intact file)
        or a checkpoint's content, loaded already; files of either runner load in both. A
        league snapshot file it refers to that is gone or damaged is a `CheckpointError`."""
        state = dict(source) if isinstance(source, Mapping) else load_checkpoint(source)
        try:
            runner.load_state_dict(state)
        except SnapshotError as error:
            where = "the checkpoint" if isinstance(source, Mapping) else str(source)
            raise CheckpointError(f"{where}: {error}") from None


UPDATE, EVALUATION = "update", "evaluation"  # the kinds of step the budget estimates


class TrainingLoop:
    """The schedule of a run over a backend that subclasses provide (`LocalRunner`,
    `RayRunner`): `version`, `_update`, `_start_evaluation`, `_finished_evaluations`,
    `state_dict` and `load_state_dict`. Checkpoints go to `out_dir` (`Checkpointer`), with
    `config`, the resolved run config."""

    def __init__(
        self,
        spec: ExperimentSpec,
        *,
        out_dir: str | Path | None = None,
        config: dict[str, Any] | None = None,
        clock: RunClock | None = None,
        hooks: Hooks = NO_HOOKS,
    ) -> None:
        self.spec = spec
        self.checkpoints = Checkpointer(out_dir, keep=spec.run.keep_checkpoints, config=config)
        self.run_config = spec.run
        self.clock = clock or RunClock()
        self.hooks = hooks
        self.iterations: int | None = None  # the run's updates, once `run` is called
        self.budget = Budget(spec.run.max_minutes, self.clock.seconds)
        self.final_evaluation: Evaluation | None = None  # of the last update, after `run`
        self.stopped = False  # `run` ended on `stop()`: no final evaluation
        self._latest: Evaluation | None = None  # the newest evaluation that finished
        self._started: dict[int, float] = {}  # when the evaluation of each version started
        self._done = False
        self._stop: Callable[[], bool] | None = None  # `run`'s, for backends that wait long

    # -- what a backend provides -----------------------------------------------------------

    @property
    def version(self) -> int:
        """The learner's version: updates made (the last one published, on Ray)."""
        raise NotImplementedError

    def _update(self, progress: float) -> dict[str, float]:
        """One collect -> learn step at `progress` of the run (`run_progress`); its metrics."""
        raise NotImplementedError

    def _start_evaluation(self, games: int) -> None:
        """Evaluate the policy of `version` against every evaluation opponent (`games`
        each): an `Evaluation` of `version` at the run's clock now, once it finishes."""
        raise NotImplementedError

    def _finished_evaluations(self, *, wait: bool) -> list[Evaluation]:
        """The evaluations that finished since the last call, oldest first (`wait`: all)."""
        raise NotImplementedError

    def weights(self) -> dict[str, Any]:
        """The policy weights of `version` (`Policy.state_dict()`)."""
        raise NotImplementedError

    def state_dict(self) -> dict[str, Any]:
        """Everything a resumed run needs, under the keys `LEARNER_KEY` .. `CLOCK_KEY`."""
        raise NotImplementedError

    def load_state_dict(self, state: dict[str, Any]) -> None:
        raise NotImplementedError

    # -- checkpoints -------------------------------------------------------------------------

    def save(self) -> Path | None:
        """Write the checkpoint of `version` (None without `out_dir`)."""
        return self.checkpoints.save(self)

    def resume(self, source: str | Path | Mapping[str, Any]) -> None:
        """Continue from a checkpoint file, folder or loaded content (`Checkpointer.resume`)."""
        self.checkpoints.resume(self, source)

    # -- the loop ----------------------------------------------------------------------------

    def run(self, iterations: int, *, stop: Callable[[], bool] | None = None) -> list[dict]:
        """Update until the learner reaches `iterations` (resumed runs continue), the budget
        cannot hold another update and the final evaluation after it, or `stop()` (asked
        between updates; the update it interrupts is checkpointed, not evaluated). Returns
        the rows logged; the last holds the final evaluation (`final_evaluation`)."""
        self.iterations = iterations
        self.stopped = False
        self._stop = stop
        history: list[dict] = []
        self._done = not self._goes_on()
        while not self._done:
            if self.stop_requested():  # between updates: the last one is saved
                self.stopped = True
                self.save()
                return history
            history.extend(self._iterate())
        if self.stopped:
            return history
        if self.final_evaluation is None:  # no update ran: evaluate what was trained before
            self.final_evaluation = self._current_evaluation()
        return history

    def stop_requested(self) -> bool:
        """Whether `run`'s `stop()` asks the run to stop (a backend waiting long asks)."""
        return self._stop is not None and self._stop()

    def iterate(self) -> dict[str, float]:
        """One update and what the schedule asks of it; the update's row."""
        return self._iterate()[-1]

    def _iterate(self) -> list[dict[str, float]]:
        """The rows logged: the update's last, after any evaluation that finished with a
        newer one during this update (each evaluation is in one row)."""
        run = self.run_config
        progress = run_progress(
            self.version, self.iterations, self.clock.seconds(), run.max_minutes
        )
        begin = self.clock.seconds()
        metrics = self._update(progress)
        self.budget.record(UPDATE, self.clock.seconds() - begin)
        iteration = self.version
        self.stopped = self.stop_requested()
        final = not self.stopped and self.iterations is not None and not self._goes_on()
        self._done = self.stopped or final
        if self.stopped or (run.checkpoint_every and iteration % run.checkpoint_every == 0):
            self.save()
        if final or (not self.stopped and self._evaluation_due(iteration)):
            self._evaluate(run.eval_games)
        finished = self._timed_evaluations(wait=final)
        # two finished in one update (a slow one): the older in a row of its own
        rows = [self._log(older.metrics()) for older in finished[:-1]]
        if finished:
            metrics.update(finished[-1].metrics())
        if final:
            self.final_evaluation = self._latest_at(iteration)
        rows.append(self._log(metrics))
        if self.hooks.update is not None:
            self.hooks.update(iteration, self.weights)
        return rows

    def _evaluation_due(self, iteration: int) -> bool:
        every = self.run_config.eval_every
        if not every or iteration % every:
            return False
        if self.budget.holds(EVALUATION, UPDATE, EVALUATION):
            return True
        log.info("iteration %d: evaluation skipped, the budget cannot hold it", iteration)
        return False

    def _goes_on(self) -> bool:
        """Whether another update is due and the budget holds it (logs why not)."""
        assert self.iterations is not None
        if self.version >= self.iterations:
            return False
        if self.budget.holds(UPDATE, EVALUATION):
            return True
        log.info(
            "wall-clock budget of %s minutes: %.1f minutes run; the next update (~%.0f s) and "
            "the final evaluation (~%.0f s) would end past it",
            self.budget.minutes,
            self.clock.seconds() / 60.0,
            self.budget.estimate(UPDATE),
            self.budget.estimate(EVALUATION),
        )
        return False

    def _timed_evaluations(self, *, wait: bool) -> list[Evaluation]:
        """`_finished_evaluations`; how long each took from its start (`_evaluate`) to when
        it was seen finished is the budget's estimate (a Ray evaluation seen an update
        late counts that update too: the estimate errs long)."""
        finished = self._finished_evaluations(wait=wait)
        for evaluation in finished:
            started = self._started.pop(evaluation.iteration, None)
            if started is not None:
                self.budget.record(EVALUATION, self.clock.seconds() - started)
            if self._latest is None or evaluation.iteration >= self._latest.iteration:
                self._latest = evaluation
        return finished

    def _evaluate(self, games: int) -> None:
        """`_start_evaluation`, timed."""
        self._started.setdefault(self.version, self.clock.seconds())
        self._start_evaluation(games)

    def _latest_at(self, iteration: int) -> Evaluation | None:
        latest = self._latest
        return latest if latest is not None and latest.iteration == iteration else None

    def _current_evaluation(self) -> Evaluation:
        """An evaluation of `version`, waited for: the newest finished one when it is of
        this version, else a new one."""
        self._timed_evaluations(wait=True)
        if self._latest_at(self.version) is None:
            self._evaluate(self.run_config.eval_games)
            self._timed_evaluations(wait=True)
        latest = self._latest_at(self.version)
        assert latest is not None, "the evaluation of the current version finished"
        return latest

    def evaluate_now(self, games: int | None = None) -> dict[str, float]:
        """`eval/<team>/*` of the policy of `version` against every evaluation opponent,
        made now (waits; pending scheduled evaluations finish first)."""
        self._timed_evaluations(wait=True)
        self._evaluate(games or self.run_config.eval_games)
        (evaluation,) = self._timed_evaluations(wait=True)
        return evaluation.metrics()

    def _log(self, metrics: dict[str, float]) -> dict[str, float]:
        if self.hooks.row is not None:
            self.hooks.row(metrics, self.version)
        return metrics
