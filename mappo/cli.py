"""How the commands (`python -m mappo.train`, `python -m mappo.evaluate`) end.

    @hydra.main(...)
    def main(cfg: DictConfig) -> None:
        run_command(lambda: report(train(schema.build(cfg), ...)))

A mistake the user can fix (a config value, a checkpoint that does not load) stops the
command with one line (`config error: ...`, `checkpoint error: ...`) and exit status 1,
before anything is written; so does a RoboCup server that keeps failing (`server error:
...`, no result is reported). Everything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from mappo.checkpoint import CheckpointError
from mappo.evaluation.games import ServerFaultError
from mappo.schema import ConfigError


def run_command(work: Callable[[], str]) -> None:
    """Run `work` and print what it returns; the user's mistakes end it with one line."""
    try:
        text = work()
    except ConfigError as error:
        sys.exit(f"config error: {error}")
    except CheckpointError as error:
        sys.exit(f"checkpoint error: {error}")
    except ServerFaultError as error:
        sys.exit(f"server error: {error}")
    print(text)
