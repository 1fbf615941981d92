"""What a run is: the config dataclasses, and the step from Hydra's config to them.

- `spec`: `ExperimentSpec`, one run's definition (env, network, PPO, opponents, rollout,
  run schedule, simulator, seed), the same on a laptop or a cluster
- `learning`: `NetworkConfig` and `PPOConfig`
- `system`: where the processes go (`SystemConfig`, `RaySystemConfig`)
- `simulator`: which simulator plays the games (`SimulatorConfig`, `make_vector_env`)
- `schema`: the structured-config schemas of `conf/` and `build`, Hydra's config to
  `TrainSettings`
"""
