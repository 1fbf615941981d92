"""A run that starts from a checkpoint or stops to go on later.

`python -m mappo.train ... resume=<run folder>` goes on in that folder from its newest intact
checkpoint; the command must compose the config the run was made with where it defines the
run (`RUN_DEFINING`), so `check_resumable` compares the two before anything starts and names
the command that goes on. A run stopped by a signal ends with the line `stopped` makes: what
was saved and that command. `init_from=` takes only a checkpoint's weights (`initial_weights`).
"""

from __future__ import annotations

import os
import shlex
import signal
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from mappo.algorithm.learner import Learner
from mappo.cli import HYDRA_DIR, Stopped
from mappo.config.schema import (
    CHECKPOINTS_DIR,
    ConfigError,
    TrainSettings,
    override_key,
    resumed_run_folder,
)
from mappo.config.spec import ExperimentSpec
from mappo.loop.checkpoint import (
    CONFIG_KEY,
    RUN_DEFINING,
    CheckpointError,
    latest_checkpoint,
    load_checkpoint,
    resume_conflicts,
)

OVERRIDES_FILE = "overrides.yaml"  # Hydra's record of a command's overrides


def stopped(settings: TrainSettings, signum: int, *, how: str) -> Stopped:
    """The one line a run stopped by `signum` ends with: what was saved, how to go on."""
    name = signal.Signals(signum).name
    checkpoints = settings.out_dir / "checkpoints"
    newest = latest_checkpoint(checkpoints)
    if newest is None:
        saved = "no checkpoint was saved"
    else:
        saved = f"its newest checkpoint is {os.path.relpath(newest, settings.out_dir)}"
    go_on = shlex.join(["python", "-m", "mappo.train", *run_overrides()])
    return Stopped(
        f"stopped by {name} {how}: {saved}; continue with: {go_on} resume={settings.out_dir}",
        signum,
    )


def check_resumable(
    settings: TrainSettings, resumed: dict[str, Any], config: Mapping[str, Any]
) -> None:
    """Stop with one line, before anything starts, when this command's config differs from
    the resumed run's where a run must stay what it was (`RUN_DEFINING`); the line names
    the differences and the command that goes on: the run's own overrides, with this
    command's others."""
    conflicts = resume_conflicts(resumed, dict(config))
    if not conflicts:
        return
    shown = ", ".join(conflicts[:3]) + (
        f" (and {len(conflicts) - 3} more)" if conflicts[3:] else ""
    )
    message = (
        f"resume={settings.resume}: a resumed run keeps its {', '.join(RUN_DEFINING)}, and "
        f"this command's differ: {shown}"
    )
    first = first_overrides(settings.resume)
    if first is not None:
        # the run's overrides where they define it, this command's everywhere else
        mine = [o for o in run_overrides() if not _defines_run(o)]
        taken = {override_key(o) for o in mine}
        theirs = [str(o) for o in OmegaConf.load(first) if not _skipped(str(o))]
        kept = [o for o in theirs if _defines_run(o) or override_key(o) not in taken]
        go_on = shlex.join(["python", "-m", "mappo.train", *kept, *mine])
        message += f"; continue with: {go_on} resume={settings.resume}"
    raise ConfigError(message)


def first_overrides(resume: Path | None) -> Path | None:
    """The overrides file of the first command of the run `resume` goes on with, or None
    (a checkpoint outside a run folder; a folder whose `.hydra/` this command rewrote)."""
    from hydra.core.hydra_config import HydraConfig

    folder = resumed_run_folder(None if resume is None else str(resume))
    if folder is None or not (folder / HYDRA_DIR / OVERRIDES_FILE).is_file():
        return None
    if HydraConfig.initialized():
        job = HydraConfig.get()
        own = Path(job.runtime.output_dir).resolve() == folder.resolve()
        if own and job.output_subdir == HYDRA_DIR:
            return None
    return folder / HYDRA_DIR / OVERRIDES_FILE


def _defines_run(override: str) -> bool:
    """An override of a `RUN_DEFINING` section, or a preset (which sets them)."""
    return override_key(override).split(".")[0] in (*RUN_DEFINING, "experiment")


def _skipped(override: str) -> bool:
    """`resume=` and Hydra's own overrides, which a command to go on does not repeat."""
    return override.startswith(("resume=", "hydra.", "+hydra.", "~hydra."))


def run_overrides() -> list[str]:
    """The command-line overrides this run was started with, but `resume=` and Hydra's own:
    a resumed run composes its config from its command line again (the checkpoint's
    weights fit only the network they were made with), so the command to go on repeats them."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return []
    return [o for o in HydraConfig.get().overrides.task if not _skipped(o)]


def initial_weights(source: Path, spec: ExperimentSpec) -> dict[str, Any]:
    """The learner weights of the checkpoint at `source` (`init_from=`), checked against
    `spec.network`: the attention networks take any team size, but not other layer sizes."""
    content = load_checkpoint(checkpoint_source(source))
    learner = content.get("learner")
    if not isinstance(learner, dict):
        raise CheckpointError(f"init_from: {source} holds no learner weights")
    try:
        Learner(spec, device="cpu", init=learner)
    except (KeyError, RuntimeError) as error:
        trained = content.get(CONFIG_KEY, {}).get("network")
        first = str(error).strip().splitlines()[0]
        raise CheckpointError(
            f"init_from: the weights of {source} do not fit this run's network "
            f"({spec.network}; they were trained with {trained}): {first}"
        ) from None
    return learner


def checkpoint_source(path: Path) -> Path:
    """A checkpoint file or folder; an earlier run's output folder means its checkpoints/."""
    nested = path / CHECKPOINTS_DIR
    return nested if path.is_dir() and nested.is_dir() else path
