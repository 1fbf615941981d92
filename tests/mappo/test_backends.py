"""The contract of the two backends: `LocalRunner` and `RayRunner` run one spec with the same
checkpoint layout and metric names (Ray adds only its system's own), and a checkpoint of
either resumes in the other (a run moves from a laptop to a cluster and back)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import torch

from football_env.params import EnvParams
from league import LeagueConfig
from mappo import metrics as M
from mappo.checkpoint import latest_checkpoint, load_checkpoint
from mappo.config import NetworkConfig, PPOConfig
from mappo.distributed import RayRunner, RaySystemConfig
from mappo.loop import TrainingLoop
from mappo.runner import LocalRunner
from mappo.spec import ExperimentSpec, RolloutConfig, RunConfig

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


@pytest.fixture(scope="module")
def runs(ray_cluster, tmp_path_factory) -> dict[str, tuple[list[dict[str, float]], Path]]:
    """Two updates of `SPEC` on each backend: their history and their last checkpoint."""
    torch.manual_seed(0)
    done = {}
    for name in ("local", "ray"):
        out_dir = tmp_path_factory.mktemp(name)
        runner = backend(name, out_dir)
        try:
            history = runner.run(iterations=2)
        finally:
            runner.close()
        saved = latest_checkpoint(out_dir / "checkpoints")
        assert saved is not None
        done[name] = (history, saved)
    return done


def test_both_backends_write_the_same_checkpoint_layout(runs) -> None:
    local, ray_ = (load_checkpoint(runs[name][1]) for name in ("local", "ray"))
    assert keys(local) - {"config."} == keys(ray_) - {"config."}
    assert local["learner"]["version"] == ray_["learner"]["version"] == 2
    assert len(local["workers"]) == len(ray_["workers"]) == SPEC.rollout.num_workers


def test_both_backends_log_the_same_metrics_and_ray_only_its_own(runs) -> None:
    local, ray_ = (set(runs[name][0][-1]) for name in ("local", "ray"))
    assert local <= ray_
    assert ray_ - local <= RAY_ONLY
    for name in ("local", "ray"):  # the schedule's evaluation, in the row of its update
        history = runs[name][0]
        assert [row[M.ITERATION] for row in history] == [1, 2]
        assert history[-1]["eval/random/score"] >= 0.0
        assert history[-1][M.EVAL_ITERATION] == 2


@pytest.mark.parametrize(("first", "then"), [("local", "ray"), ("ray", "local")])
def test_a_checkpoint_of_either_backend_resumes_in_the_other(runs, first, then, tmp_path):
    saved = runs[first][1]
    runner = backend(then, tmp_path)
    try:
        runner.resume(saved)
        assert runner.version == 2
        assert (
            runner.learner.state_dict()["agent_steps"]
            == load_checkpoint(saved)["learner"]["agent_steps"]
        )
        history = runner.run(iterations=3)
        saved_again = runner.save()
    finally:
        runner.close()
    assert [row[M.ITERATION] for row in history] == [3]
    assert saved_again is not None
    assert saved_again.parent == tmp_path / "checkpoints"
    assert load_checkpoint(saved_again)["learner"]["version"] == 3
