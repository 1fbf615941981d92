"""How the commands (`python -m mappo.train`, `python -m mappo.evaluate`) end.

    @hydra.main(...)
    def main(cfg: DictConfig) -> None:
        run_command(lambda: report(train(schema.build(cfg), ...)), out_dir=Path(cfg.out_dir))

A mistake the user can fix (a config value, a checkpoint that does not load) stops the
command with one line (`config error: ...`, `checkpoint error: ...`) and exit status 1,
before anything is written (the output folder Hydra made for it is removed when it holds
nothing else); so does a RoboCup server that keeps failing (`server error: ...`, no result
is reported). A run stopped by a signal ends with the one line of its `Stopped` and the
shell's status for that signal (130 for SIGINT, 143 for SIGTERM). Everything else is a bug
and keeps its traceback.
"""

from __future__ import annotations

import shutil
import signal
import sys
from collections.abc import Callable
from pathlib import Path

from mappo.config.schema import ConfigError
from mappo.evaluation.games import ServerFaultError
from mappo.loop.checkpoint import CheckpointError

HYDRA_DIR = ".hydra"


class Stopped(Exception):
    """A command stopped by a signal (`signum`), after saving what it says in its message."""

    def __init__(self, message: str, signum: int) -> None:
        super().__init__(message)
        self.signum = signum

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


def run_command(work: Callable[[], str], *, out_dir: Path | None = None) -> None:
    """Run `work` and print what it returns; the user's mistakes end it with one line, and
    remove `out_dir` when it holds only what Hydra wrote before `work` ran."""
    try:
        text = work()
    except ConfigError as error:
        _discard(out_dir)
        sys.exit(f"config error: {error}")
    except CheckpointError as error:
        _discard(out_dir)
        sys.exit(f"checkpoint error: {error}")
    except ServerFaultError as error:
        sys.exit(f"server error: {error}")
    except Stopped as stop:
        print(stop, file=sys.stderr)
        sys.exit(stop.exit_status)
    except KeyboardInterrupt:  # before training began, or where no handler was installed
        print("interrupted (SIGINT) before training began: nothing was saved", file=sys.stderr)
        sys.exit(128 + signal.SIGINT)
    print(text)


def _discard(out_dir: Path | None) -> None:
    """Remove a run folder that holds only Hydra's files and empty logs; of a resumed run's
    folder, only the config Hydra wrote for this command (`.hydra/resumed_<time>/`)."""
    if out_dir is None or not out_dir.is_dir():
        return
    own = _own_config_dir()
    if own is not None and own.parent.name == HYDRA_DIR:
        shutil.rmtree(out_dir / own, ignore_errors=True)
    for path in out_dir.rglob("*"):
        if path.is_dir() or HYDRA_DIR in path.relative_to(out_dir).parts:
            continue
        if path.suffix == ".log" and path.stat().st_size == 0:
            continue
        return
    shutil.rmtree(out_dir, ignore_errors=True)


def _own_config_dir() -> Path | None:
    """Where Hydra wrote this command's config, relative to its output folder (None
    outside a Hydra app)."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return None
    subdir = HydraConfig.get().output_subdir
    return None if subdir is None else Path(subdir)
