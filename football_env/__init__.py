"""A fast batched 2D football simulator for multi-agent RL (1v1 to 11v11)."""

from football_env.core import StepOutput, outcome, reset, step
from football_env.kernel_cache import refresh_football_env
from football_env.observation import OBS_KEYS, observe
from football_env.params import AWAY, HOME, EnvParams
from football_env.state import EnvState, make_state, mirror

refresh_football_env()  # before any kernel compiles: numba checks one source file only

__all__ = [
    "AWAY",
    "HOME",
    "OBS_KEYS",
    "EnvParams",
    "EnvState",
    "StepOutput",
    "make_state",
    "mirror",
    "observe",
    "outcome",
    "reset",
    "step",
]
