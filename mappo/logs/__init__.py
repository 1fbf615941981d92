"""What a run records and how it is read back.

- `metrics`: the names of the logged metrics
- `history`: `metrics.jsonl`, one row per update (`MetricsLog`, `read_history`)
- `wandb_logger`, `wandb_reader`: the Weights & Biases run, written and read offline
"""
