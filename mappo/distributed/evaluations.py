"""Evaluations as Ray tasks beside the training: one task per opponent with the policy of an
update, collected once all of that update's tasks have finished.

    tasks = EvaluationTasks(spec, load_eval_opponents(spec.run.eval_opponents, spec.simulator))
    tasks.start(published.weights, iteration=10, seconds=clock.seconds(), games=100)
    for evaluation in tasks.finished(wait=False):   # those done by now, oldest first
        ...
"""

from __future__ import annotations

from dataclasses import dataclass

import ray

from mappo.config.spec import ExperimentSpec
from mappo.distributed.actors import submit_evaluation
from mappo.evaluation.contestants import Contestant
from mappo.loop.schedule import Evaluation


@dataclass(frozen=True)
class PendingEvaluation:
    """An evaluation in flight: its tasks by opponent label, for the policy of update
    `iteration` (at `seconds` on the run's clock)."""

    iteration: int
    seconds: float
    refs: dict[str, ray.ObjectRef]


class EvaluationTasks:
    """The run's evaluations against `teams` (bots by name; a checkpoint team's weights are
    put into the object store once, for every evaluation)."""

    def __init__(self, spec: ExperimentSpec, teams: list[Contestant]) -> None:
        self.spec = spec
        self.opponents = [
            (team.label, team.who if isinstance(team.who, str) else ray.put(team.who))
            for team in teams
        ]
        self.pending: list[PendingEvaluation] = []

    def start(self, weights: ray.ObjectRef, *, iteration: int, seconds: float, games: int) -> None:
        """`games` games of the policy `weights` (of update `iteration`) against each team."""
        refs = {
            label: submit_evaluation(
                weights,
                network=self.spec.network,
                opponent=opponent,
                games=games,
                params=self.spec.env,
                seed=self.spec.seed + iteration,
                simulator=self.spec.simulator,
            )
            for label, opponent in self.opponents
        }
        self.pending.append(PendingEvaluation(iteration, seconds, refs))

    def finished(self, *, wait: bool) -> list[Evaluation]:
        """The evaluations whose tasks have all finished (all of them, with `wait`)."""
        pending = [ref for evaluation in self.pending for ref in evaluation.refs.values()]
        if not pending:
            return []
        ready = set(ray.wait(pending, num_returns=len(pending), timeout=None if wait else 0)[0])
        finished: list[Evaluation] = []
        for evaluation in list(self.pending):
            if all(ref in ready for ref in evaluation.refs.values()):
                self.pending.remove(evaluation)
                results = ray.get(list(evaluation.refs.values()))
                scores = dict(zip(evaluation.refs, results, strict=True))
                finished.append(Evaluation(evaluation.iteration, evaluation.seconds, scores))
        return finished
