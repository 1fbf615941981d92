"""The actors: plain-class hosts for `RolloutWorker`, `Learner` and `LeagueManager`, and the
tasks (an evaluation's games, a tournament's chunks), wrapped with `ray.remote` here and
nowhere else.

    league = start_league(make_scheme(config, seed=0))
    learner = start_learner(num_cpus=1, num_gpus=0, spec=spec, device="cpu", num_threads=1)
    published = ray.get(learner.publish.remote())            # Published(version 0)
    worker = start_rollout_worker(num_cpus=1, league=league, spec=spec, index=0)
    trajectories, info, state = worker.collect.remote(published)    # three ObjectRefs
    result = ray.get(learner.update.remote([trajectories]))  # refs in a list: not resolved here

The hosts hold the plain objects and add only what crossing process boundaries needs:
weights published once per version with `ray.put`, opponent weights cached by
`(opponent id, version)`, CPU copies of state dicts.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import ray
import torch
from ray.actor import ActorHandle
from ray.util.scheduling_strategies import (
    NodeAffinitySchedulingStrategy,
    PlacementGroupSchedulingStrategy,
)

from football_env.params import EnvParams
from league.core import GameResult, OpponentChoice, OpponentKind, OpponentScheme, Weights
from league.manager import LeagueManager, OpponentWeights
from mappo.algorithm.learner import Learner
from mappo.algorithm.rollout import RolloutWorker, collect_fragment
from mappo.algorithm.trajectory import Trajectory
from mappo.config.learning import NetworkConfig
from mappo.config.simulator import FOOTBALL_ENV, SimulatorConfig
from mappo.config.spec import ExperimentSpec
from mappo.evaluation.games import EvalResult, evaluate
from mappo.networks.policy import Policy

OPPONENT_CACHE_SIZE = 8  # opponent weight sets a worker keeps (a league samples few at once)


@dataclass(frozen=True)
class Published:
    """The newest learner weights, as the driver's registry hands them to every collect call.

    `weights` is nested in this dataclass, so Ray passes the reference and the worker fetches
    the tensors only when `version` differs from the one it holds.
    """

    version: int
    shaping: bool  # the learner's curriculum: shaped rewards on or off for this version
    weights: ray.ObjectRef  # -> Weights (CPU), put once per version by the learner actor


@dataclass(frozen=True)
class FragmentInfo:
    """The small half of a collect call: what the driver reads about a fragment."""

    worker_index: int
    policy_version: int  # the learner version that collected it
    agent_steps: int  # summed over its trajectories
    nbytes: int  # the trajectories' array bytes (`Trajectory.nbytes`), summed
    node_id: str  # the Ray node the worker runs on
    metrics: dict[str, float] = field(default_factory=dict)  # the worker's train/* and env/*


@dataclass(frozen=True)
class UpdateResult:
    """What one `LearnerHost.update` returns to the driver."""

    metrics: dict[str, float]  # the learner's losses/*, train/*, env/*
    published: Published  # the weights of the new version
    seconds: float  # the whole call, fetching the fragments included (learner busy time)
    fragments: int  # fragments the learner resolved from ObjectRefs itself
    trajectories: int


class RemoteLeague:
    """The league actor as a worker's `LeagueClient`: results are sent without waiting, and
    opponent weights are cached by `(opponent id, version)`."""

    def __init__(self, league: ActorHandle) -> None:
        self._league = league
        self._cache: OrderedDict[tuple[str, int], Weights] = OrderedDict()

    def sample(self) -> OpponentChoice:
        return cast(OpponentChoice, ray.get(self._league.sample.remote()))

    def opponent(self, choice: OpponentChoice) -> tuple[OpponentChoice, Weights | None]:
        if choice.kind is not OpponentKind.WEIGHTS:
            return choice, None
        assert choice.version is not None
        key = (choice.opponent_id, choice.version)
        if key not in self._cache:
            served: OpponentWeights = ray.get(self._league.fetch_weights.remote(key[0]))
            assert served.weights is not None
            assert served.choice.version is not None
            choice, key = served.choice, (served.choice.opponent_id, served.choice.version)
            self._cache[key] = served.weights
        self._cache.move_to_end(key)
        while len(self._cache) > OPPONENT_CACHE_SIZE:
            self._cache.popitem(last=False)
        return choice, self._cache[key]

    def record(self, results: Sequence[GameResult]) -> None:
        self._league.record.remote(list(results))


class RolloutHost:
    """The run's `index`-th `RolloutWorker`, which picks up weights itself and plays the
    opponents the league actor picks (`collect_fragment`)."""

    def __init__(self, *, league: ActorHandle, spec: ExperimentSpec, index: int) -> None:
        torch.set_num_threads(1)
        self.worker = RolloutWorker(spec, index)
        self.worker_index = index
        self.node_id = ray.get_runtime_context().get_node_id()
        self._league = RemoteLeague(league)
        self._weights_id: bytes | None = None  # the ObjectRef id of the weights now loaded

    def close(self) -> None:
        """Stop the worker's simulator processes (its rcssservers) before the actor goes."""
        self.worker.close()

    def node(self) -> str:
        return self.node_id

    @ray.method(num_returns=3)
    def collect(
        self, published: Published
    ) -> tuple[list[Trajectory], FragmentInfo, dict[str, Any]]:
        """One fragment with the newest weights, against an opponent the league picks, and
        the worker's state after it (`RolloutWorker.state_dict`, for checkpoints)."""
        if published.weights.binary() != self._weights_id:
            self.worker.set_weights(ray.get(published.weights), published.version)
            self._weights_id = published.weights.binary()
        trajectories, metrics = collect_fragment(
            self.worker, self._league, shaping=published.shaping
        )
        info = FragmentInfo(
            worker_index=self.worker_index,
            policy_version=published.version,
            agent_steps=sum(t.agent_steps for t in trajectories),
            nbytes=sum(t.nbytes for t in trajectories),
            node_id=self.node_id,
            metrics=metrics,
        )
        return trajectories, info, self.worker.state_dict()

    def load_state(self, state: dict[str, Any]) -> None:
        """Continue the games of a saved worker state; the next `collect` loads its weights."""
        self.worker.load_state_dict(state)
        self._weights_id = None


class LearnerHost:
    """A `Learner` that resolves trajectory references itself and publishes its weights."""

    def __init__(
        self,
        *,
        spec: ExperimentSpec,
        device: str,
        num_threads: int,
        init: Mapping[str, Any] | None = None,
    ) -> None:
        torch.set_num_threads(num_threads)
        self.learner = Learner(spec, device=device, init=init)
        self._published: Published | None = None

    def device(self) -> str:
        return str(self.learner.device)

    def node(self) -> str:
        return ray.get_runtime_context().get_node_id()

    def publish(self) -> Published:
        """Put the current weights in the object store (once per version) and describe them."""
        version = self.learner.version
        if self._published is None or self._published.version != version:
            ref = ray.put(self.learner.weights())
            self._published = Published(version, self.learner.shaping, ref)
        return self._published

    def update(self, fragments: list[ray.ObjectRef], progress: float = 0.0) -> UpdateResult:
        """One PPO update on fragments given by reference (each a list of trajectories);
        `progress`: the fraction of the run spent (`Learner.update`)."""
        begin = time.perf_counter()
        trajectories = [t for fragment in ray.get(fragments) for t in fragment]
        metrics = self.learner.update(trajectories, progress)
        published = self.publish()
        return UpdateResult(
            metrics=metrics,
            published=published,
            seconds=time.perf_counter() - begin,
            fragments=len(fragments),
            trajectories=len(trajectories),
        )

    def state_dict(self) -> dict[str, Any]:
        return to_cpu(self.learner.state_dict())

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.learner.load_state_dict(state)
        self._published = None  # a restored version may reuse a number with other weights


def to_cpu(value: Any) -> Any:
    """`value` with every tensor in its containers moved to the CPU (for a GPU learner)."""
    if isinstance(value, torch.Tensor):
        return value.detach().cpu()
    if isinstance(value, Mapping):
        return {key: to_cpu(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(to_cpu(item) for item in value)
    return value


def evaluate_weights(
    weights: Weights,
    *,
    network: NetworkConfig,
    opponent: Policy | str,
    games: int,
    params: EnvParams,
    seed: int,
    simulator: SimulatorConfig = FOOTBALL_ENV,
) -> EvalResult:
    """The games of a policy with `weights` against `opponent`, a bot name or a policy (a
    task: weights and policies come resolved)."""
    torch.set_num_threads(1)
    policy = Policy(network).eval()
    policy.load_state_dict(weights)
    return evaluate(policy, opponent, games=games, params=params, seed=seed, simulator=simulator)


# a Ray `scheduling_strategy`
Scheduling = str | PlacementGroupSchedulingStrategy | NodeAffinitySchedulingStrategy

_RolloutActor = ray.remote(RolloutHost)
_LearnerActor = ray.remote(LearnerHost)
_LeagueActor = ray.remote(LeagueManager)
# Evaluation asks for no CPU: the workers and the learner may hold every CPU of the cluster
# for good, and a task waiting for one would never run. It shares the CPUs with them.
_evaluate_task = ray.remote(num_cpus=0)(evaluate_weights)  # type: ignore[arg-type]

# Ray's stubs type `.remote()` of actor classes and keyword-only tasks loosely: the
# functions below state what they start.


def start_rollout_worker(
    *, num_cpus: float, scheduling: Scheduling = "SPREAD", **kwargs: Any
) -> ActorHandle:
    """A `RolloutHost` actor (keyword arguments as its constructor); `scheduling` places it
    (a bundle of the system's reservation, or spread over the nodes)."""
    options = {"num_cpus": num_cpus, "scheduling_strategy": scheduling}
    return cast(ActorHandle, _RolloutActor.options(**options).remote(**kwargs))


def start_learner(
    *, num_cpus: float, num_gpus: int, scheduling: Scheduling = "DEFAULT", **kwargs: Any
) -> ActorHandle:
    """A `LearnerHost` actor (keyword arguments as its constructor)."""
    options = {"num_cpus": num_cpus, "num_gpus": num_gpus, "scheduling_strategy": scheduling}
    return cast(ActorHandle, _LearnerActor.options(**options).remote(**kwargs))


def start_league(scheme: OpponentScheme) -> ActorHandle:
    """A `LeagueManager` actor over `scheme`; it only bookkeeps, so it holds no CPU. It runs
    on the driver's node, where the run's folder (and a league's snapshot files) live."""
    here = NodeAffinitySchedulingStrategy(
        node_id=ray.get_runtime_context().get_node_id(), soft=False
    )
    return cast(
        ActorHandle, _LeagueActor.options(num_cpus=0, scheduling_strategy=here).remote(scheme)
    )


def submit_evaluation(weights: ray.ObjectRef, **kwargs: Any) -> ray.ObjectRef:
    """`evaluate_weights` as a task; the `weights` reference is resolved on its node."""
    return cast(ray.ObjectRef, _evaluate_task.remote(weights, **kwargs))  # type: ignore[call-arg]


def as_task(function: Callable[..., Any], *, num_cpus: float) -> Any:
    """`function` as a Ray task of `num_cpus` CPUs: `.remote(*args, **kwargs)` submits a call
    and returns its `ObjectRef` (a tournament's chunks, `mappo.distributed.tournament`)."""
    return ray.remote(num_cpus=num_cpus)(function)
