"""`ExperimentSpec`: everything that defines a training run, made once, read by every part.

    spec = ExperimentSpec(env=EnvParams.for_team_size(2), opponent=FixedConfig("naive"))
    LocalRunner(spec).run(iterations=100)                   # one process
    RayRunner(spec, RaySystemConfig()).run(iterations=100)  # the same run over Ray actors
    RolloutWorker(spec, index=3)                            # what either runner builds

`mappo.config.schema.build` makes one from the Hydra config (`TrainSettings.spec`). The parts:

| field        | type               | Hydra keys                                          |
|--------------|--------------------|-----------------------------------------------------|
| `env`        | `EnvParams`        | `env.*`                                             |
| `network`    | `NetworkConfig`    | `network.*`                                         |
| `ppo`        | `PPOConfig`        | `ppo.*`                                             |
| `curriculum` | `CurriculumConfig` | `curriculum.*`                                      |
| `opponent`   | a league config    | `opponent.*`                                        |
| `rollout`    | `RolloutConfig`    | `rollout.*` (workers, games, fragments, both sides) |
| `run`        | `RunConfig`        | `run.*` (evaluations, checkpoints, the budget)      |
| `simulator`  | `SimulatorConfig`  | `simulator.*`                                       |
| `seed`       | int                | `seed`                                              |

Where the learner runs (`device`) and how the Ray system is laid out (`system.*`:
`mappo.config.system`) are not part of the experiment: the same spec runs on a laptop or a cluster.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from football_env.params import EnvParams
from league import SchemeConfig, SelfPlayConfig
from mappo.algorithm.curriculum import CurriculumConfig
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.simulator import FOOTBALL_ENV, SimulatorConfig

WORKER_SEED_STRIDE = 1000  # worker i of a run with seed s plays seed s * 1000 + i


@dataclass(frozen=True)
class RolloutConfig:
    """How experience is collected: the workers, their games and the fragments' shape."""

    num_workers: int = 1
    games_per_worker: int = 16  # games each worker plays at once
    fragment_length: int = 400  # steps per trajectory fragment
    chunk_length: int = 25  # steps per recurrent training chunk; divides fragment_length
    both_sides: bool = False  # self-play: learn from both teams' experience

    def __post_init__(self) -> None:
        for name in ("num_workers", "games_per_worker", "fragment_length", "chunk_length"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive int, got {value!r}")
        if self.fragment_length % self.chunk_length:  # recurrent chunks tile a fragment
            raise ValueError(
                f"fragment_length ({self.fragment_length}) must be a multiple of "
                f"chunk_length ({self.chunk_length})"
            )


@dataclass(frozen=True)
class RunConfig:
    """When to evaluate and checkpoint, and the wall-clock budget."""

    eval_every: int = 10  # iterations; 0 disables
    eval_games: int = 50
    # the bots; with `simulator.action_mode=hybrid` (where they cannot play) the server's teams
    eval_opponents: tuple[str, ...] = ("random", "naive", "teamwork")
    checkpoint_every: int = 10  # iterations; 0 disables
    keep_checkpoints: int = 3
    max_minutes: float | None = None  # the run's wall-clock budget, resumes included
    self_play_only: bool = False  # True: a handcrafted training opponent is a config error

    def __post_init__(self) -> None:
        if self.max_minutes is not None and not self.max_minutes > 0:
            raise ValueError(f"run.max_minutes must be > 0 or null, got {self.max_minutes}")


@dataclass(frozen=True)
class ExperimentSpec:
    """One training run's definition (see the module docstring for where each part comes
    from)."""

    env: EnvParams
    network: NetworkConfig = field(default_factory=NetworkConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    opponent: SchemeConfig = field(default_factory=SelfPlayConfig)
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    run: RunConfig = field(default_factory=RunConfig)
    simulator: SimulatorConfig = FOOTBALL_ENV
    seed: int = 0

    def __post_init__(self) -> None:
        home, away = self.env.team_sizes
        if self.rollout.both_sides and home != away:  # one policy learns both teams' games
            raise ValueError(f"both_sides needs equal team sizes, got {home}v{away}")
        if self.network.action_size != self.simulator.action_size:
            raise ValueError(
                f"network.action_size {self.network.action_size} differs from the "
                f"{self.simulator.action_size} values of simulator.action_mode="
                f"{self.simulator.action_mode!r} (build the spec's network with that size)"
            )

    def worker_seed(self, index: int) -> int:
        """The seed of the run's `index`-th rollout worker (a replaced worker gets a new
        index, so new games)."""
        return self.seed * WORKER_SEED_STRIDE + index
