"""football_env inside the MARL libraries people train with (optional extras).

- `torchrl_env`: `FootballTorchRLEnv`, a batched TorchRL `EnvBase` (`pip install -e ".[torchrl]"`)
"""
