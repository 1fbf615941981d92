"""The training loop and its in-process backend.

- `schedule`: `TrainingLoop`, the run's schedule (update, evaluate, checkpoint, log) within
  its wall-clock budget, shared by both backends; `Hooks`, what the caller does
- `local`: `LocalRunner`, every part in this process (`mappo.distributed`: as Ray actors)
- `checkpoint`: checkpoint files, atomic and loaded with `weights_only=True`
- `interrupts`: SIGINT and SIGTERM stop a run after its update in progress
"""
