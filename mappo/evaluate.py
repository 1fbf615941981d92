"""A tournament from the command line: `python -m mappo.evaluate teams=[random,naive,teamwork]`.

Hydra composes `conf/evaluate.yaml` (and a `logger` option); its schema (`EvaluateSchema`)
rejects unknown keys and wrong types while composing, and `build` checks the values, parses
the teams and names the key of any mistake. Then, top to bottom: load every team (bots,
checkpoints), play the round robin (`mappo.evaluation.tournament`), write the tables and
figures (`mappo.evaluation.analysis.report`), log them to wandb when `logger` enables it,
print the matrix.

    python -m mappo.evaluate teams=[random,naive,teamwork] games=500 team_size=11 out=DIR
    python -m mappo.evaluate 'teams=[naive,teamwork,"league=outputs/run/checkpoints"]'
    python -m mappo.evaluate teams=[naive,league:outputs/run,league3:outputs/run@nearest3]
    python -m mappo.evaluate games=20 team_size=2 env.episode_length=100 logger=wandb_offline
    python -m mappo.evaluate simulator.name=rcss team_size=2 games=4 batch=2 \
        teams=[rcss_naive,mine:outputs/run] out=DIR

A team is `[label=]source[@nearestK]` (`label:source` works unquoted on the command line;
see `mappo.evaluation.tournament`). `simulator` (`mappo.config.simulator.SimulatorConfig`) says
where the games run: football_env, or `rcss`, the RoboCup server through `rcss_bridge`,
where `rcss_naive` (the rcss naive team) may play too, every game of a batch on its own
rcssserver (so `batch` is the number of servers at once) and the team metrics and heatmaps
come from the trainer's true state. The games follow the rules the policies trained under
(`env.physics`, `env.kick_aim` from their checkpoints, unless given). Everything lands in
`out` (default `outputs/evaluate/<date_time>`, Hydra's run folder; `<out>/<job number>` in a
`-m` sweep): the files of `mappo.evaluation.analysis.report`, `.hydra/` and `evaluate.log`.
A bad key, value, team or checkpoint stops the run before any game with one `config error: ...` or
`checkpoint error: ...` line and exit status 1; the result files are written only once every
game is played."""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final, List, Optional  # noqa: UP035 (OmegaConf needs them)

import hydra
import torch
import wandb
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import MISSING, DictConfig, OmegaConf

from football_env.params import EnvParams
from football_env.teams import PAPER_TEAMS
from mappo.cli import run_command
from mappo.config import schema
from mappo.config.schema import (
    SCHEMA_GROUP,
    ConfigError,
    SimulatorSchema,
    check_no_unknown_keys,
    check_server,
    make_config,
    mirror,
)
from mappo.config.simulator import SimulatorConfig
from mappo.evaluation.analysis import report, tables
from mappo.evaluation.contestants import (
    RULES,
    Contestant,
    TeamError,
    TeamSpec,
    check_contestant,
    check_labels,
    check_simulator,
    check_source,
    load_contestant,
    parse_team,
    team_rules,
)
from mappo.evaluation.games import n_games
from mappo.evaluation.tournament import Dispatch, TournamentResult, run_tournament
from mappo.logs.wandb_logger import WandbConfig, WandbLogger
from mappo.loop.checkpoint import CheckpointError

log = logging.getLogger(__name__)

CONFIG_DIR = Path(__file__).resolve().parent.parent / "conf"
CONFIG_NAME = "evaluate"

# What a tournament logs to wandb (at step 0).
OUTCOMES_TABLE: Final = "tournament/outcomes"  # the outcome matrix: team, one column per team
WDL_TABLE: Final = "tournament/wdl"  # `tables.WDL_COLUMNS`
TEAM_METRICS_TABLE: Final = "tournament/team_metrics"  # `tables.METRIC_COLUMNS` vs reference
METRICS_TABLE: Final = "tournament/metrics"  # `tables.METRIC_COLUMNS`, every pairing
IMAGE_PREFIX: Final = "tournament/figures/"  # + the PNG's file stem


@dataclass
class EnvSchema(mirror(EnvParams, exclude=("team_sizes", "shaping", *RULES))):  # type: ignore[misc]
    """The tournament's game settings (`env`): EnvParams' fields but the team sizes
    (`team_size`) and shaping (off); the rules are the policies' own unless given."""

    physics: Optional[str] = None  # noqa: UP045  None: as the policies trained ("paper" for bots)
    kick_aim: Optional[str] = None  # noqa: UP045  None: as the policies trained ("ahead")


@dataclass
class EvaluateSchema:
    """The primary config of `python -m mappo.evaluate` (`conf/evaluate.yaml`)."""

    name: str = "evaluate"  # names the output folder and the wandb run
    teams: List[str] = field(default_factory=lambda: list(PAPER_TEAMS))  # noqa: UP006
    games: int = 500  # per pairing, sides swapped for half (the paper plays 500)
    team_size: int = 11  # players per side; checkpoints play at this size whatever they trained at
    batch: int = 250  # games played at once (memory grows with it)
    workers: int = 0  # 0: play here; > 0: Ray tasks, at most this many at a time
    address: Optional[str] = None  # noqa: UP045 (Ray: None starts a local cluster, "auto" joins)
    seed: int = 0
    # the opponent of the team-metrics table; None: naive where it plays, else the first team
    reference: Optional[str] = None  # noqa: UP045 (OmegaConf needs Optional)
    deterministic: bool = False  # policies play their mean action instead of sampling
    progress: bool = True  # a progress bar with an ETA on stderr
    # torch threads of this process: the policies' batched inference is small, and more
    # threads only contend with other processes (with two tournaments running, a third on
    # a 2-core machine took 2.4x as long with torch's default of 2 threads as with 1)
    torch_threads: int = 1
    out: str = MISSING  # everything is written here
    env: Any = field(default_factory=EnvSchema)  # game settings (team sizes: `team_size`)
    simulator: Any = field(default_factory=SimulatorSchema)  # football_env or rcss
    logger: Any = MISSING


@dataclass(frozen=True)
class EvaluateSettings:
    """A validated tournament config."""

    name: str
    teams: tuple[TeamSpec, ...]
    games: int
    batch: int
    workers: int
    address: str | None
    seed: int
    reference: str
    deterministic: bool
    progress: bool
    out: Path
    params: EnvParams  # under the rules given (`rules`), else the defaults till teams load
    logger: WandbConfig
    simulator: SimulatorConfig = field(default_factory=SimulatorConfig)
    torch_threads: int = 1
    rules: Mapping[str, Any] = field(default_factory=dict)  # env.physics, env.kick_aim if given


def register() -> None:
    """The schemas in Hydra's ConfigStore (the training ones too: `logger` uses them)."""
    schema.register()
    ConfigStore.instance().store(group=SCHEMA_GROUP, name=CONFIG_NAME, node=EvaluateSchema)


register()


def build(cfg: DictConfig, *, out: str | Path | None = None) -> EvaluateSettings:
    """The `EvaluateSettings` of a composed config (`out` replaces `cfg.out`); `ConfigError`
    names the key of a bad value."""
    check_no_unknown_keys(cfg, path="")
    values: dict[str, Any] = OmegaConf.to_container(cfg, resolve=True)  # type: ignore[assignment]
    for key, low in (("games", 1), ("batch", 1), ("workers", 0), ("torch_threads", 1)):
        if values[key] < low:
            raise ConfigError(f"{key} must be an integer >= {low}, got {values[key]}")
    size = values["team_size"]
    env = {key: value for key, value in values["env"].items() if key not in RULES}
    rules = {key: values["env"][key] for key in RULES if values["env"][key] is not None}
    params = make_config(
        "env", EnvParams, {**env, "team_sizes": (size, size), "shaping": False},
        paths={"team_sizes": "team_size"},
    )  # fmt: skip
    params = under_rules(params, rules)
    simulator = make_config("simulator", SimulatorConfig, values["simulator"])
    check_server(simulator)
    try:
        teams = tuple(parse_team(text) for text in values["teams"])
        check_labels([t.label for t in teams])
        for spec in teams:
            check_source(spec)
            check_simulator(spec, simulator)
    except TeamError as error:
        raise ConfigError(f"teams: {error}") from None
    labels = [t.label for t in teams]
    reference = values["reference"]
    if reference is None:
        reference = "naive" if "naive" in labels else labels[0]
    elif reference not in labels:
        raise ConfigError(f"reference: {reference!r} is not one of the teams {labels}")
    return EvaluateSettings(
        name=values["name"],
        teams=teams,
        games=values["games"],
        batch=values["batch"],
        workers=values["workers"],
        address=values["address"],
        seed=values["seed"],
        reference=reference,
        deterministic=values["deterministic"],
        progress=values["progress"],
        torch_threads=values["torch_threads"],
        out=Path(values["out"] if out is None else out),
        params=params,
        logger=make_config("logger", WandbConfig, values["logger"]),
        simulator=simulator,
        rules=rules,
    )


def under_rules(params: EnvParams, rules: Mapping[str, Any]) -> EnvParams:
    """`params` under `rules` (`EnvParams.under`: physics "rcss" puts the game on the
    server's pitch unless another is given); `ConfigError` naming the env keys."""
    try:
        return params.under(**rules)
    except ValueError as error:
        keys = ", ".join(f"env.{key}" for key in rules) or "env"
        raise ConfigError(f"{keys}: {error}") from None


def teams_params(settings: EvaluateSettings, contestants: Sequence[Contestant]) -> EnvParams:
    """The games' params: `settings.params` under the rules the policies trained under
    (`team_rules`), those given in `env` first; `ConfigError` when they cannot combine."""
    given = settings.rules
    rules = {} if set(given) >= set(RULES) else team_rules(contestants)
    params = under_rules(settings.params, {**rules, **given})
    if params != settings.params:
        adopted = ", ".join(f"{key} {value}" for key, value in rules.items() if key not in given)
        log.info("playing by the rules the policies trained under: %s", adopted)
    return params


def evaluate_teams(settings: EvaluateSettings, *, config: Mapping[str, Any]) -> TournamentResult:
    """Load the teams, play, write the report into `settings.out`, log it to wandb."""
    torch.set_num_threads(settings.torch_threads)
    contestants = []
    for spec in settings.teams:
        try:
            contestants.append(load_contestant(spec))
            check_contestant(contestants[-1], settings.simulator)
        except TeamError as error:
            raise ConfigError(f"teams: {error}") from None
        except CheckpointError as error:
            one_line = " ".join(str(error).split())  # torch's messages span lines
            raise CheckpointError(f"team {spec.label!r}: {one_line}") from None
    try:
        params = teams_params(settings, contestants)
    except TeamError as error:
        raise ConfigError(f"teams: {error}") from None
    n = params.team_sizes[0]
    log.info(
        "%s: %d teams, %d games per pairing, %dv%d on %s, batch %d, %s",
        settings.name,
        len(contestants),
        settings.games,
        n,
        n,
        settings.simulator.name,
        settings.batch,
        f"{settings.workers} Ray workers" if settings.workers else "in this process",
    )
    servers = min(settings.batch, settings.games) * max(settings.workers, 1)
    if settings.simulator.on_server and servers > (os.cpu_count() or 1):
        log.warning("up to %d rcssserver processes at once on %d cores: lower batch", servers,
                    os.cpu_count() or 1)  # fmt: skip
    result = run_tournament(
        contestants,
        params=params,
        games=settings.games,
        batch=settings.batch,
        seed=settings.seed,
        deterministic=settings.deterministic,
        dispatch=ray_dispatch(settings.workers, settings.address),
        progress=settings.progress,
        simulator=settings.simulator,
    )
    files = report.write_report(result, settings.out, reference=settings.reference)
    if settings.logger.mode != "disabled":
        with WandbLogger(
            settings.logger, name=settings.name, run_config=config, out_dir=settings.out
        ) as logger:
            log_to_wandb(logger, result, files, reference=settings.reference)
    return result


def ray_dispatch(workers: int, address: str | None) -> Dispatch | None:
    """`workers > 0`: the tournament's chunks run as Ray tasks (`RayChunks`); 0: here."""
    if workers == 0:
        return None
    from mappo.distributed.tournament import RayChunks

    return RayChunks(workers=workers, address=address)


def log_to_wandb(
    logger: WandbLogger,
    result: TournamentResult,
    files: Mapping[str, Path],
    *,
    reference: str,
) -> None:
    """The tables and every figure of the report, at step 0."""
    mean, _, _ = tables.outcome_matrix(result)
    labels = result.labels
    rows = [
        [None if isinstance(v, float) and math.isnan(v) else v for v in row]
        for row in tables.square_rows(labels, mean.tolist())
    ]
    logger.log_table(OUTCOMES_TABLE, ["team", *labels], rows, 0)
    logger.log_table(WDL_TABLE, tables.WDL_COLUMNS, tables.wdl_rows(result), 0)
    logger.log_table(
        TEAM_METRICS_TABLE,
        tables.METRIC_COLUMNS,
        tables.metric_rows(result, opponent=reference),
        0,
    )
    logger.log_table(METRICS_TABLE, tables.METRIC_COLUMNS, tables.metric_rows(result), 0)
    images = {
        IMAGE_PREFIX + path.stem: wandb.Image(str(path))
        for name, path in files.items()
        if name.endswith(".png")
    }
    logger.run.log(images, step=0)


def summary(settings: EvaluateSettings, result: TournamentResult, seconds: float) -> str:
    """What the command prints: the outcome matrix, the team metrics and where the files are."""
    return "\n".join(
        [
            f"{settings.name}: {len(result.labels)} teams, {settings.games} games per pairing "
            f"on {settings.simulator.name}, {seconds:.0f} s"
            + (
                f"; {n_games(result.voided)} cut short by server faults: void, their chunks "
                "played again"
                if result.voided
                else ""
            ),
            "",
            tables.outcomes_markdown(result),
            "",
            tables.team_metrics_markdown(result, reference=settings.reference),
            "",
            f"Outputs in {settings.out.resolve()}/: "
            + ", ".join(sorted(p.name for p in settings.out.glob("*") if p.is_file())),
        ]
    )


@hydra.main(version_base="1.3", config_path=str(CONFIG_DIR), config_name=CONFIG_NAME)
def main(cfg: DictConfig) -> None:
    begin = time.perf_counter()

    def work() -> str:
        settings = build(cfg, out=HydraConfig.get().runtime.output_dir)
        config = OmegaConf.to_container(cfg, resolve=True)
        result = evaluate_teams(settings, config=config)  # type: ignore[arg-type]
        return summary(settings, result, time.perf_counter() - begin)

    run_command(work)


if __name__ == "__main__":
    main()
