"""football_env as BenchMARL tasks: `FootballTask.TWO_V_TWO` and `ELEVEN_V_ELEVEN`, the home
team learning against a handcrafted one ("naive" by default).

    from benchmarl.algorithms import MappoConfig          # or IppoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models import MlpConfig

    experiment = Experiment(
        task=FootballTask.TWO_V_TWO.get_task(),           # get_task({"opponent": "teamwork"})
        algorithm_config=MappoConfig.get_from_yaml(),
        model_config=MlpConfig.get_from_yaml(),
        seed=0,
        config=ExperimentConfig.get_from_yaml(),
    )
    experiment.run()

A task's env is `FootballTorchRLEnv` (BenchMARL is built on TorchRL) of BenchMARL's
`num_envs` games, with one agent group, `home` (`home_0`, ...), its actions the continuous
`[move, rotate]` in [-1, 1]². BenchMARL's MLPs take one vector per agent, so a transform
flattens football_env's observation dict into `("home", "observation_vector")` (its entries
in `OBS_KEYS` order). The tasks' configs (`team_size`, `opponent`, `episode_length`) live
here, not in BenchMARL's `conf/task` folder: `get_task()` fills in the defaults of
`TASK_CONFIGS` (BenchMARL's hydra runner, `benchmarl/run.py task=...`, only knows the tasks
of its own folder). Training gets no global state: MAPPO's critic sees every home player's
observation.

Needs benchmarl 1.5.2, installed without its dependencies beside the `torchrl` extra
(README, "Training with other libraries"): its metadata asks for torchrl < 0.12 and
torchvision, but it runs on torchrl 0.15 and never imports torchvision. It imports one name
that torchrl has since renamed, `SyncDataCollector` (torchrl 0.11 made it a deprecated
subclass of `Collector`, 0.13 removed it), so this module puts the old name back before
importing benchmarl.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torchrl.collectors
from torchrl.data import Composite
from torchrl.envs import CatTensors, EnvBase, FlattenObservation, Transform

if not hasattr(torchrl.collectors, "SyncDataCollector"):  # torchrl >= 0.13: benchmarl's name
    setattr(torchrl.collectors, "SyncDataCollector", torchrl.collectors.Collector)  # noqa: B010

from benchmarl.environments.common import Task, TaskClass

from football_env.integrations.torchrl_env import RENAMED, FootballTorchRLEnv
from football_env.observation import OBS_KEYS, OPPONENTS, TEAMMATES
from football_env.params import HOME, TEAM_NAMES, EnvParams

ENV_NAME = "football_env"
GROUP = TEAM_NAMES[HOME]
OBSERVATION = (GROUP, "observation_vector")  # the flat observation BenchMARL's models read
TASK_CONFIGS: dict[str, dict[str, Any]] = {
    "TWO_V_TWO": {"team_size": 2, "opponent": "naive", "episode_length": 400},
    "ELEVEN_V_ELEVEN": {"team_size": 11, "opponent": "naive", "episode_length": 400},
}


class FootballTask(Task):
    """The football_env tasks; `get_task(config)` overrides their `TASK_CONFIGS` entries."""

    TWO_V_TWO = None
    ELEVEN_V_ELEVEN = None

    @staticmethod
    def associated_class() -> type[TaskClass]:
        return FootballTaskClass

    def get_task(self, config: dict[str, Any] | None = None) -> TaskClass:
        unknown = set(config or {}) - set(TASK_CONFIGS[self.name])
        if unknown:
            raise ValueError(
                f"unknown task options {sorted(unknown)}; valid: {TASK_CONFIGS[self.name]}"
            )
        return FootballTaskClass(
            name=self.name, config={**TASK_CONFIGS[self.name], **(config or {})}
        )


class FootballTaskClass(TaskClass):
    """How BenchMARL builds and reads a football_env task (see the module docstring)."""

    @property
    def params(self) -> EnvParams:
        return EnvParams.for_team_size(self.config["team_size"]).replace(
            episode_length=self.config["episode_length"]
        )

    def get_env_fun(
        self, num_envs: int, continuous_actions: bool, seed: int | None, device: Any
    ) -> Callable[[], EnvBase]:
        params, opponent = self.params, self.config["opponent"]
        return lambda: FootballTorchRLEnv(
            num_envs, params, opponent=opponent, seed=seed or 0, device=device
        )

    def get_env_transforms(self, env: EnvBase) -> list[Transform]:
        """Each home player's observation dict as one vector, `OBSERVATION`."""
        keys = [(GROUP, "observation", RENAMED.get(key, key)) for key in OBS_KEYS]
        nested = [(GROUP, "observation", key) for key in (TEAMMATES, OPPONENTS)]  # [.., n, F]
        return [
            FlattenObservation(-2, -1, in_keys=nested, allow_positive_dim=False),
            CatTensors(in_keys=keys, out_key=OBSERVATION, del_keys=True),
        ]

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def max_steps(self, env: EnvBase) -> int:
        return self.config["episode_length"]

    def has_render(self, env: EnvBase) -> bool:
        return False

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return {GROUP: [f"{GROUP}_{i}" for i in range(self.params.team_sizes[HOME])]}

    def observation_spec(self, env: EnvBase) -> Composite:
        """The flat observation alone, per game (BenchMARL's specs have no batch dims)."""
        group = env.full_observation_spec_unbatched[GROUP]
        return Composite(
            {GROUP: Composite({OBSERVATION[1]: group[OBSERVATION[1]]}, shape=group.shape)}
        )

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec_unbatched

    def info_spec(self, env: EnvBase) -> Composite | None:
        return None

    def state_spec(self, env: EnvBase) -> Composite | None:
        return None

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        return None

    @staticmethod
    def env_name() -> str:
        return ENV_NAME
