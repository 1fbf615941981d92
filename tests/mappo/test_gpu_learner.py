"""The learner's GPU, as far as a machine without one can check it: on a cluster that
declares a GPU (Ray counts resources; it does not look for hardware) `learner_gpu=auto`
reserves the GPU in the learner's bundle and gives the learner the `cuda` device, and a
torch without CUDA then stops the start with the reason and leaves nothing behind;
`learner_gpu=never` keeps the learner on the CPU there. The CUDA computations themselves
run only where a GPU is (`tests/mappo/test_runner.py` has the CUDA case).

The cluster is the script's own, in a subprocess: the session cluster has no GPU.
"""

from __future__ import annotations

import json
import sys
import time

import pytest
import torch

from football_env.params import EnvParams
from mappo.algorithm.learner import Learner
from mappo.config.spec import ExperimentSpec

pytestmark = pytest.mark.skipif(
    torch.cuda.is_available(), reason="checks the CPU-only path; a CUDA machine runs the real one"
)


def test_a_cuda_learner_without_cuda_says_how_to_fix_it() -> None:
    with pytest.raises(RuntimeError, match=r"sees no CUDA device.*learner_gpu=never"):
        Learner(ExperimentSpec(env=EnvParams.for_team_size(1)), device="cuda")


def test_the_learner_gets_the_clusters_gpu_only_when_asked(script_report) -> None:
    report = script_report(__file__, "--fake-gpu")
    auto = report["auto"]
    assert auto["learner_bundle"] == {"CPU": 1.0, "GPU": 1.0}
    assert "sees no CUDA device" in auto["error"]
    assert auto["left_reserved"] == []  # the failed start gave its reservation back
    assert auto["alive_actors"] == 0
    never = report["never"]
    assert never["learner_bundle"] == {"CPU": 1.0}
    assert never["device"] == "cpu"
    assert never["versions"] == [1]


def fake_gpu_main() -> None:
    """A 2-CPU, 1-"GPU" cluster: one runner per mode; prints a JSON report."""
    import ray
    from ray.util import placement_group_table

    from mappo.config.learning import NetworkConfig
    from mappo.config.spec import RolloutConfig, RunConfig
    from mappo.distributed import RayRunner, RaySystemConfig
    from mappo.distributed.reservation import LEARNER_BUNDLE
    from mappo.logs import metrics as M

    torch.set_num_threads(1)
    ray.init(address="local", num_cpus=2, num_gpus=1, include_dashboard=False)
    spec = ExperimentSpec(
        env=EnvParams.for_team_size(1).replace(episode_length=25),
        network=NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8),
        rollout=RolloutConfig(games_per_worker=2, fragment_length=25, chunk_length=25),
        run=RunConfig(eval_every=0),
    )

    def learner_bundles() -> list[dict[str, float]]:
        return [
            group["bundles"][LEARNER_BUNDLE]
            for group in placement_group_table().values()
            if group["state"] != "REMOVED"
        ]

    def alive_actors() -> int:
        """Actors still alive, once killed ones had 10 s to be reported dead."""
        for _ in range(100):
            actors = ray._private.state.actors().values()  # from the GCS; needs no dashboard
            alive = sum(a["State"] == "ALIVE" for a in actors)
            if alive == 0:
                break
            time.sleep(0.1)
        return alive

    report: dict[str, dict] = {"auto": {}, "never": {}}
    seen: list[dict[str, float]] = []
    real_reserve = sys.modules["mappo.distributed.system"].reserve

    def spying_reserve(bundles, **kw):
        seen.append(bundles[LEARNER_BUNDLE])
        return real_reserve(bundles, **kw)

    sys.modules["mappo.distributed.system"].reserve = spying_reserve
    try:
        RayRunner(spec, RaySystemConfig(learner_gpu="auto"))
    except Exception as error:  # the learner actor's constructor error, wrapped by Ray
        report["auto"]["error"] = str(error)
    report["auto"]["learner_bundle"] = seen[-1]
    report["auto"]["left_reserved"] = learner_bundles()
    report["auto"]["alive_actors"] = alive_actors()
    runner = RayRunner(spec, RaySystemConfig(learner_gpu="never"))
    try:
        report["never"]["learner_bundle"] = seen[-1]
        report["never"]["device"] = ray.get(runner.learner_actor.device.remote())
        report["never"]["versions"] = [int(m[M.ITERATION]) for m in runner.run(iterations=1)]
    finally:
        runner.close()
        ray.shutdown()
    print(json.dumps(report))


if __name__ == "__main__" and "--fake-gpu" in sys.argv:
    fake_gpu_main()
