"""`FootballTask`: football_env as BenchMARL tasks (benchmarl, installed without its deps)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

if importlib.util.find_spec("benchmarl") is None:
    pytest.skip(
        "needs benchmarl: pip install --no-deps benchmarl (README, Training with other libraries)",
        allow_module_level=True,
    )

# first: importing it makes benchmarl importable beside torchrl >= 0.13
from football_env.integrations.benchmarl_task import OBSERVATION, FootballTask  # noqa: I001
from benchmarl.algorithms import IppoConfig, MappoConfig
from benchmarl.experiment import Callback, Experiment, ExperimentConfig
from benchmarl.models import MlpConfig
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from football_env.observation import obs_shapes
from football_env.params import HOME

EPISODE = 20
FRAMES = 4 * EPISODE  # frames per iteration: 4 games for one episode each


@pytest.mark.parametrize(
    ("task", "players"), [(FootballTask.TWO_V_TWO, 2), (FootballTask.ELEVEN_V_ELEVEN, 11)]
)
def test_the_tasks_env_passes_torchrls_spec_check_with_one_flat_observation(task, players):
    task = task.get_task({"episode_length": EPISODE})
    env = task.get_env_fun(num_envs=3, continuous_actions=True, seed=0, device="cpu")()
    env = TransformedEnv(env, task.get_env_transforms(env)[0].clone())
    for transform in task.get_env_transforms(env)[1:]:
        env.append_transform(transform)
    check_env_specs(env)
    width = sum(int(np.prod(shape)) for shape in obs_shapes(task.params, HOME).values())
    assert task.observation_spec(env)[OBSERVATION].shape == (players, width)  # per game
    assert task.group_map(env) == {"home": [f"home_{i}" for i in range(players)]}
    assert env.rollout(3)[("next", *OBSERVATION)].shape == (3, 3, players, width)


def test_unknown_task_options_are_refused():
    with pytest.raises(ValueError, match="unknown task options"):
        FootballTask.TWO_V_TWO.get_task({"team": 3})


class Losses(Callback):
    """Each iteration's losses, `{name: [per minibatch]}` (BenchMARL's `training_td`)."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: list[dict[str, list[float]]] = []

    def on_train_end(self, training_td, group):
        assert group == "home"
        self.seen.append(
            {key: value.tolist() for key, value in training_td.items() if key.startswith("loss")}
        )


@pytest.mark.parametrize("algorithm", [MappoConfig, IppoConfig], ids=["mappo", "ippo"])
@pytest.mark.parametrize(
    "task", [FootballTask.TWO_V_TWO, FootballTask.ELEVEN_V_ELEVEN], ids=["2v2", "11v11"]
)
def test_two_iterations_of_benchmarls_experiment(algorithm, task, tmp_path, one_thread):
    config = ExperimentConfig.get_from_yaml()
    config.max_n_iters, config.max_n_frames = 2, None
    config.on_policy_collected_frames_per_batch = FRAMES
    config.on_policy_n_envs_per_worker = 4
    config.on_policy_n_minibatch_iters = 1
    config.on_policy_minibatch_size = FRAMES // 2
    config.evaluation, config.render, config.loggers = False, False, []
    config.create_json, config.checkpoint_at_end = False, False
    config.save_folder = str(tmp_path)
    model = MlpConfig.get_from_yaml()
    model.num_cells = [32]
    losses = Losses()
    experiment = Experiment(
        task=task.get_task({"episode_length": EPISODE}),
        algorithm_config=algorithm.get_from_yaml(),
        model_config=model,
        seed=0,
        config=config,
        callbacks=[losses],
    )
    experiment.run()
    assert experiment.n_iters_performed == 2
    assert experiment.total_frames == 2 * FRAMES
    assert len(losses.seen) == 2  # per iteration, the one group's
    for step in losses.seen:
        assert {"loss_objective", "loss_critic", "loss_entropy"} <= set(step)
        assert all(len(values) == 2 for values in step.values())  # 2 minibatches of FRAMES // 2
        assert np.isfinite(list(step.values())).all(), step
