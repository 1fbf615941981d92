"""The contract of the two backends: `LocalRunner` and `RayRunner` run one spec with the same
checkpoint layout and metric names (Ray adds only its system's own), and a checkpoint of
either resumes in the other: a run moves from a laptop to a cluster and back."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import torch

from football_env.params import EnvParams
from league import LeagueConfig
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.distributed import RayRunner, RaySystemConfig
from mappo.logs import metrics as M
from mappo.loop.checkpoint import load_checkpoint
from mappo.loop.local import LocalRunner
from mappo.loop.schedule import TrainingLoop

SPEC = ExperimentSpec(
    env=EnvParams.for_team_size(2).replace(episode_length=50),
    network=NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16),
    ppo=PPOConfig(epochs=1),
    opponent=LeagueConfig(snapshot_every=1, include_latest=True, min_games=0),
    rollout=RolloutConfig(num_workers=2, games_per_worker=2, fragment_length=50, chunk_length=25),
    run=RunConfig(eval_every=2, eval_games=2, eval_opponents=("random",), checkpoint_every=2),
    seed=5,
)
# what only the Ray system has to say: its batches' lag and losses, its workers' restarts,
# the learner's share of the update and the object store
RAY_ONLY = {
    M.POLICY_LAG_MAX,
    M.DROPPED_FRAGMENTS,
    M.WORKER_RESTARTS,
    M.LOST_FRAGMENTS,
    M.WORKERS_DELIVERING,
    M.LEARNER_BUSY,
    M.FRAGMENT_BYTES_PER_STEP,
    M.OBJECT_STORE_MIB,
    M.OBJECT_STORE_OBJECTS,
    M.OBJECT_STORE_SPILLED_MIB,
}


def backend(name: str, out_dir: Path) -> TrainingLoop:
    if name == "local":
        return LocalRunner(SPEC, out_dir=out_dir)
    return RayRunner(SPEC, RaySystemConfig(batch_fragments=2), out_dir=out_dir)


def keys(tree: Any, prefix: str = "") -> set[str]:
    """The dotted key paths of nested dicts (lists and leaves end a path)."""
    if not isinstance(tree, dict):
        return {prefix}
    return set().union(*(keys(value, f"{prefix}{key}.") for key, value in tree.items()))


PER_MEMBER = ("league/p/", "league/win_rate/", "league/games/")  # + the member's id


def names(row: dict[str, float]) -> set[str]:
    """A row's metric names, those of the league's members by prefix only (members join as
    the run goes)."""
    return {next((p for p in PER_MEMBER if key.startswith(p)), key) for key in row}


@dataclass
class Leg:
    """One backend's part of the chain: its rows, the version it resumed from (None: from
    scratch) and the checkpoint it saved at its end."""

    history: list[dict[str, float]]
    resumed_at: int | None
    saved: Path


@pytest.fixture(scope="module")
def chain(ray_cluster, tmp_path_factory) -> dict[str, Leg]:
    """One run of `SPEC` over both backends: updates 1-2 locally, 3 on Ray (resumed from the
    local checkpoint), 4 locally again (resumed from Ray's), each leg in a folder of its own
    (one Ray start for the whole module)."""
    torch.manual_seed(0)
    legs: dict[str, Leg] = {}
    source: Path | None = None
    for name, until in (("local", 2), ("ray", 3), ("local again", 4)):
        out_dir = tmp_path_factory.mktemp(name.replace(" ", "_"))
        runner = backend(name.split()[0], out_dir)
        try:
            resumed_at = None
            if source is not None:
                runner.resume(source)
                resumed_at = runner.version
            history = runner.run(iterations=until)
            saved = runner.save()
        finally:
            runner.close()
        assert saved is not None
        assert saved.parent == out_dir / "checkpoints"
        legs[name] = Leg(history, resumed_at, saved)
        source = saved
    return legs


def test_both_backends_write_the_same_checkpoint_layout(chain) -> None:
    local, ray_ = (load_checkpoint(chain[name].saved) for name in ("local", "ray"))
    assert keys(local) - {"config."} == keys(ray_) - {"config."}
    assert len(local["workers"]) == len(ray_["workers"]) == SPEC.rollout.num_workers


def test_both_backends_log_the_same_metrics_and_ray_only_its_own(chain) -> None:
    local, ray_ = (names(chain[name].history[-1]) for name in ("local", "ray"))
    assert local <= ray_
    assert ray_ - local <= RAY_ONLY
    for name in ("local", "ray"):  # the last update's row holds its (final) evaluation
        last = chain[name].history[-1]
        assert last["eval/random/score"] >= 0.0
        assert last[M.EVAL_ITERATION] == last[M.ITERATION]


def test_a_checkpoint_of_either_backend_resumes_in_the_other(chain) -> None:
    learners = [load_checkpoint(leg.saved)["learner"] for leg in chain.values()]
    assert [learner["version"] for learner in learners] == [2, 3, 4]
    assert chain["ray"].resumed_at == 2
    assert chain["local again"].resumed_at == 3
    rows = [[int(row[M.ITERATION]) for row in leg.history] for leg in chain.values()]
    assert rows == [[1, 2], [3], [4]]  # no update twice, none lost
    steps = [learner["agent_steps"] for learner in learners]
    assert steps == [2 * steps[0] // 2, 3 * steps[0] // 2, 4 * steps[0] // 2]
