"""Structured-config schemas of `conf/` and the step from a composed config to real configs.

Two checks stand between a command line and a training run:

1. Types and keys, while Hydra composes. Every group option in `conf/` starts from a schema
   in Hydra's ConfigStore (`defaults: [/schema/<group>@_here_, _self_]`), so `ppo.clipp=0.2`
   or `ppo.lr=fast` fails before anything runs. The schemas are generated from the real
   config dataclasses (`EnvParams`, `NetworkConfig`, `PPOConfig`, `CurriculumConfig`,
   `RolloutConfig`, `RunConfig`, the league configs, `SystemConfig`, `RaySystemConfig`,
   `WandbConfig`), so every field of those is
   a config key with the same default, and a field added there is a key here at once.
   OmegaConf knows fewer types: `Literal[...]` becomes `str` and `X | None` `Optional[X]`.
2. Values, in `build`: it constructs the real dataclasses, whose `__post_init__` checks
   ranges and choices, and turns their errors into a `ConfigError` naming the config key
   (`opponent.psi`). It also rejects keys added with `+key=value`, which Hydra lets through.

Groups and where their values go:

| key          | its schema mirrors              | and it becomes                              |
|--------------|---------------------------------|---------------------------------------------|
| `env`        | `EnvParams`                     | `EnvParams`                                 |
| `network`    | `NetworkConfig`                 | `NetworkConfig`                             |
| `opponent`   | the league config of its `name` | `SelfPlayConfig`, `PolyakConfig`, ...       |
| `system`     | `SystemConfig`,                 | `SystemConfig`, and `RaySystemConfig` when  |
|              | `RaySystemConfig`               | `runner` is "ray"                           |
| `rollout`    | `RolloutConfig`                 | `RolloutConfig`                             |
| `logger`     | `WandbConfig`                   | `WandbConfig`                               |
| `ppo`        | `PPOConfig`                     | `PPOConfig`                                 |
| `curriculum` | `CurriculumConfig`              | `CurriculumConfig`                          |
| `run`        | `RunConfig`                     | `RunConfig`                                 |
| `simulator`  | `SimulatorConfig`               | `SimulatorConfig` (football_env or rcss)    |
"""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Optional, TypeVar

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from football_env.params import EnvParams
from league.config import CONFIG_TYPES, NAME_KEY, FixedConfig, LeagueConfig, SchemeConfig
from mappo import zoo
from mappo.algorithm.curriculum import CurriculumConfig
from mappo.algorithm.players import SERVER_ONLY
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.simulator import BOTS_PLAY_SIMPLE, SimulatorConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.config.system import RaySystemConfig, SystemConfig
from mappo.evaluation.contestants import TeamError, eval_opponents, with_init_team
from mappo.logs.wandb_logger import WandbConfig
from mappo.networks.policy import ACTION_SIZE
from rcss_bridge.env.config import RCSS_TEAMS, rcss_script

T = TypeVar("T")

SCHEMA_GROUP = "schema"  # ConfigStore group of the schemas (conf/ files name `/schema/<x>`)


RAY_FIELDS = tuple(f.name for f in dataclasses.fields(RaySystemConfig))
# keys that moved, and where to: an old key on the command line is a one-line error
MOVED_KEYS = {
    **{f"system.{k}": f"rollout.{k}" for k in ("num_workers", "games_per_worker")},
    **{f"system.{k}": f"rollout.{k}" for k in ("fragment_length", "chunk_length")},
    "run.both_sides": "rollout.both_sides",
}


def override_key(override: str) -> str:
    """The key a command-line override sets: `+a.b=1` and `~a.b` set `a.b`."""
    return override.lstrip("+~").split("=", 1)[0]


def moved_key(overrides: list[str]) -> str | None:
    """The one-line message for the first override of a key that moved (`MOVED_KEYS`), or
    None. Checked on the command line before Hydra composes (it would reject the key with
    its own multi-line error)."""
    for override in overrides:
        key = override_key(override)
        if key in MOVED_KEYS:
            value = override.split("=", 1)[1] if "=" in override else ""
            return f"{key} is now {MOVED_KEYS[key]} ({MOVED_KEYS[key]}={value})"
    return None


@dataclass(frozen=True)
class TrainSettings:
    """Everything a training run needs, as the validated dataclasses of each part."""

    name: str
    iterations: int  # train until the learner has made this many updates
    resume: Path | None  # a checkpoint file, a checkpoints folder or a run's output folder
    init_from: Path | None  # the same kinds of source: a fresh run starts from its weights
    out_dir: Path
    spec: ExperimentSpec  # the experiment: env, network, PPO, opponents, rollout, run, seed
    system: SystemConfig  # where it runs
    logger: WandbConfig
    ray: RaySystemConfig | None  # set when system.runner is "ray"


class ConfigError(ValueError):
    """A config value that a real config dataclass rejects; the message names the key."""


# -- schemas -------------------------------------------------------------------------------


def mirror(
    *classes: type, exclude: tuple[str, ...] = (), first: dict[str, Any] | None = None
) -> type:
    """A structured-config dataclass with the fields and defaults of the dataclasses
    `classes`, in order (one group may configure several).

    `exclude` leaves fields out; `first` maps extra field names to defaults placed first.
    """
    fields: list[tuple[str, Any, Any]] = [
        (name, type(default), dataclasses.field(default=default))
        for name, default in (first or {}).items()
    ]
    for cls in classes:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if f.name in exclude:
                continue
            if f.default is not dataclasses.MISSING:
                default = dataclasses.field(default=f.default)
            else:
                default = dataclasses.field(default_factory=f.default_factory)
            fields.append((f.name, _omegaconf_type(hints[f.name]), default))
    return dataclasses.make_dataclass(f"{classes[0].__name__}Schema", fields)


def _omegaconf_type(hint: Any) -> Any:
    """The nearest annotation OmegaConf validates: Literal -> its values' type, X | None ->
    Optional[X], tuple[X, ...] -> Tuple[X, ...]."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Literal:
        (kind,) = {type(a) for a in args}
        return kind
    if origin in (typing.Union, types.UnionType):
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1 and len(args) == 2:
            return Optional[_omegaconf_type(rest[0])]  # noqa: UP045 (OmegaConf needs Optional)
    if origin is tuple:
        return typing.Tuple[tuple(_omegaconf_type(a) if a is not ... else ... for a in args)]  # noqa: UP006
    if hint in (int, float, bool, str):
        return hint
    raise TypeError(f"no OmegaConf type for the config field annotation {hint!r}")


EnvSchema = mirror(EnvParams)
# fields the trainer sets from other keys, not config keys themselves
DERIVED_FIELDS: dict[type, tuple[str, ...]] = {NetworkConfig: ("action_size",)}  # simulator's
NetworkSchema = mirror(NetworkConfig, exclude=DERIVED_FIELDS[NetworkConfig])
PPOSchema = mirror(PPOConfig)
CurriculumSchema = mirror(CurriculumConfig)
RolloutSchema = mirror(RolloutConfig)
RunSchema = mirror(RunConfig)
SystemSchema = mirror(SystemConfig, RaySystemConfig)
LoggerSchema = mirror(WandbConfig)
SimulatorSchema = mirror(SimulatorConfig)
OPPONENT_SCHEMAS = {name: mirror(cls, first={NAME_KEY: name}) for name, cls in CONFIG_TYPES.items()}


@dataclass
class TrainSchema:
    """The primary config (`conf/config.yaml`); groups are checked by their own schemas."""

    name: str = "train"  # names the run (output folder, wandb run)
    seed: int = 0
    iterations: int = 100  # learner updates; a resumed run continues up to this number
    # a checkpoint file, a checkpoints/ folder or an earlier run's output folder: the run
    # goes on in that folder (hydra.run.dir=<other> for a new one); `auto`: this job's own
    # folder's newest checkpoint, if any (a sweep run in parts)
    resume: Optional[str] = None  # noqa: UP045 (OmegaConf needs Optional)
    # the same kinds of source, or a zoo team (zoo:<name>): the policy and critic start from
    # its weights (optimisers, counters, league fresh), e.g. a 2v2 team trained on at 11v11
    init_from: Optional[str] = None  # noqa: UP045 (OmegaConf needs Optional)
    out_dir: str = MISSING  # `${hydra:runtime.output_dir}`: everything the run writes
    env: Any = MISSING
    network: Any = MISSING
    opponent: Any = MISSING
    system: Any = MISSING
    logger: Any = MISSING
    ppo: Any = dataclasses.field(default_factory=PPOSchema)
    curriculum: Any = dataclasses.field(default_factory=CurriculumSchema)
    rollout: Any = dataclasses.field(default_factory=RolloutSchema)
    run: Any = dataclasses.field(default_factory=RunSchema)
    simulator: Any = dataclasses.field(default_factory=SimulatorSchema)


RESUME_AUTO = "auto"  # resume=auto: the output folder's own newest checkpoint, if it has one
CHECKPOINTS_DIR = "checkpoints"


def resumed_run_folder(resume: str | None) -> Path | None:
    """The run folder that holds the checkpoint `resume` names (a run folder, its
    `checkpoints/` folder or a file in it), or None (no resume, `auto`, or a checkpoint
    outside a run folder): a resumed run goes on in that folder."""
    if resume is None or resume == RESUME_AUTO:
        return None
    path = Path(resume)
    if path.is_dir() and (path / CHECKPOINTS_DIR).is_dir():
        return path
    if path.is_dir() and path.name == CHECKPOINTS_DIR:
        return path.parent
    if path.is_file() and path.parent.name == CHECKPOINTS_DIR:
        return path.parent.parent
    return None


def _run_dir(resume: str | None, fresh: str) -> str:
    """`hydra.run.dir`: the resumed run's folder, else `fresh`."""
    folder = resumed_run_folder(resume)
    return fresh if folder is None else str(folder)


def _output_subdir(resume: str | None, output_dir: str, now: str) -> str:
    """`hydra.output_subdir`: `.hydra`, or `.hydra/resumed_<now>` when the run goes on in
    its own folder (its first config stays where it was)."""
    folder = resumed_run_folder(resume)
    if folder is None or folder.resolve() != Path(output_dir).resolve():
        return ".hydra"
    return f".hydra/resumed_{now}"


def register() -> None:
    """Store the schemas in Hydra's ConfigStore and the resolvers `conf/config.yaml` uses
    (idempotent); call before composing."""
    for name, resolver in (("resume_run_dir", _run_dir), ("resume_subdir", _output_subdir)):
        if not OmegaConf.has_resolver(name):
            OmegaConf.register_new_resolver(name, resolver)
    store = ConfigStore.instance()
    store.store(group=SCHEMA_GROUP, name="train", node=TrainSchema)
    for name, node in (
        ("env", EnvSchema),
        ("network", NetworkSchema),
        ("system", SystemSchema),
        ("logger", LoggerSchema),
    ):
        store.store(group=SCHEMA_GROUP, name=name, node=node)
    for name, node in OPPONENT_SCHEMAS.items():
        store.store(group=SCHEMA_GROUP, name=f"opponent_{name}", node=node)


# -- composed config -> real configs -------------------------------------------------------


def build(cfg: DictConfig) -> TrainSettings:
    """The validated `TrainSettings` of a composed config, or a `ConfigError`."""
    check_no_unknown_keys(cfg, path="")
    values: dict[str, Any] = OmegaConf.to_container(cfg, resolve=True)  # type: ignore[assignment]
    if not isinstance(values["iterations"], int) or values["iterations"] < 1:
        raise ConfigError(f"iterations must be a positive integer, got {values['iterations']!r}")
    resume, init_from = values["resume"], values["init_from"]
    if init_from is not None:  # a zoo team starts a run as its file does
        try:
            init_from = values["init_from"] = zoo.resolve(init_from)
        except zoo.ZooError as error:
            raise ConfigError(f"init_from: {error}") from None
    if resume == RESUME_AUTO:  # a sweep run again in the same folders goes on where it was
        own = Path(values["out_dir"]) / CHECKPOINTS_DIR
        resume = str(own) if own.is_dir() and any(own.glob("checkpoint_*.pt")) else None
        values["resume"] = resume
    for key in ("resume", "init_from"):
        if values[key] is not None and not Path(values[key]).exists():
            raise ConfigError(f"{key}: no checkpoint file or folder at {values[key]}")
    opponent_values = {k: v for k, v in values["opponent"].items() if k != NAME_KEY}
    system_values = values["system"]
    system = make_config(
        "system", SystemConfig, {k: v for k, v in system_values.items() if k not in RAY_FIELDS}
    )
    env = make_config("env", EnvParams, values["env"])
    network = make_config("network", NetworkConfig, values["network"])
    ppo = make_config("ppo", PPOConfig, values["ppo"])
    curriculum = make_config("curriculum", CurriculumConfig, values["curriculum"])
    opponent = make_config("opponent", _opponent_type(values["opponent"]), opponent_values)
    rollout = make_config("rollout", RolloutConfig, values["rollout"])
    run = make_config("run", RunConfig, values["run"])
    simulator = make_config("simulator", SimulatorConfig, values["simulator"])
    check_server(simulator)
    network = dataclasses.replace(network, action_size=simulator.action_size)
    check_action_mode(simulator, opponent)
    if run.self_play_only:
        check_self_play_only(opponent)
    if simulator.action_mode != "simple" and run.eval_opponents == RunConfig().eval_opponents:
        # the default bots play [move, rotate]: in other action modes the server's own teams
        run = dataclasses.replace(run, eval_opponents=tuple(RCSS_TEAMS))
    try:
        run = dataclasses.replace(
            run, eval_opponents=with_init_team(run.eval_opponents, init_from=init_from)
        )
        eval_opponents(run.eval_opponents, simulator)
    except TeamError as error:
        raise ConfigError(f"run.eval_opponents: {error}") from None
    try:
        spec = ExperimentSpec(
            env=env,
            network=network,
            ppo=ppo,
            curriculum=curriculum,
            opponent=opponent,
            rollout=rollout,
            run=run,
            simulator=simulator,
            seed=values["seed"],
        )
    except ValueError as error:  # parts that do not fit together: both_sides and the sizes
        raise ConfigError(f"rollout.both_sides: {error}") from None
    return TrainSettings(
        name=values["name"],
        iterations=values["iterations"],
        resume=None if resume is None else Path(resume),
        init_from=None if init_from is None else Path(init_from),
        out_dir=Path(values["out_dir"]),
        spec=spec,
        system=system,
        logger=make_config("logger", WandbConfig, values["logger"]),
        ray=make_config("system", RaySystemConfig, {k: system_values[k] for k in RAY_FIELDS})
        if system.runner == "ray"
        else None,
    )


def check_action_mode(simulator: SimulatorConfig, opponent: SchemeConfig) -> None:
    """A `ConfigError` for a server team (`rcss_naive`, `ext=`) as the fixed opponent off the
    server, and for football_env's handcrafted opponents in games of hybrid actions (they play
    `[move, rotate]`)."""
    if isinstance(opponent, FixedConfig) and rcss_script(opponent.team) is not None:
        if not simulator.on_server:
            raise ConfigError(f"opponent.team: {opponent.team!r}: {SERVER_ONLY}")
        return  # the server plays it, in any action mode
    if simulator.action_size == ACTION_SIZE:
        return
    if isinstance(opponent, FixedConfig):
        raise ConfigError(f"opponent.team: {opponent.team!r} {BOTS_PLAY_SIMPLE}")
    if isinstance(opponent, LeagueConfig) and opponent.handcrafted:
        raise ConfigError(
            f"opponent.handcrafted: {list(opponent.handcrafted)} {BOTS_PLAY_SIMPLE}; "
            "set opponent.handcrafted=[]"
        )


def check_self_play_only(opponent: SchemeConfig) -> None:
    """A `ConfigError` for a handcrafted training opponent (a fixed team, a league's
    `handcrafted` members) in a run that trains by self-play only, as the paper did (the
    bots there play in evaluations only)."""
    if isinstance(opponent, FixedConfig):
        bots = [opponent.team]
    elif isinstance(opponent, LeagueConfig):
        bots = list(opponent.handcrafted)
    else:
        return
    if bots:
        raise ConfigError(
            f"opponent: {bots} would be training opponents, and run.self_play_only=true "
            "trains against the policy's own copies only (choose opponent=polyak, league "
            "or self_play, or set run.self_play_only=false)"
        )


def check_server(simulator: SimulatorConfig) -> None:
    """A `ConfigError` naming `simulator.binary` when the rcss simulator has no server."""
    try:
        simulator.find_server()
    except ValueError as error:
        raise ConfigError(f"simulator.{error}") from None


def _opponent_type(values: Mapping[str, Any]) -> Callable[..., SchemeConfig]:
    name = values[NAME_KEY]
    if name not in CONFIG_TYPES:
        raise ConfigError(
            f"opponent.{NAME_KEY} must be one of {sorted(CONFIG_TYPES)}, got {name!r}"
        )
    return CONFIG_TYPES[name]


def make_config(
    group: str,
    cls: Callable[..., T],
    values: Mapping[str, Any],
    *,
    paths: Mapping[str, str] | None = None,
) -> T:
    """`cls(**values)` (lists as tuples), its ValueError/TypeError re-raised naming the keys.

    The real dataclasses name the offending field in their messages; every field name found
    there is reported as its config path (`group.field`, or `paths[field]`).
    """
    kwargs = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as error:
        message = str(error)
        names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
        found = [n for n in names if re.search(rf"(?<!\w){n}(?!\w)", message)]
        where = ", ".join((paths or {}).get(n, f"{group}.{n}") for n in found) or group
        raise ConfigError(f"{where}: {message}") from None


def check_no_unknown_keys(node: Any, *, path: str) -> None:
    """Keys a schema does not define (Hydra lets `+key=value` add them) are errors."""
    if not isinstance(node, DictConfig):
        return
    schema = OmegaConf.get_type(node)
    if dataclasses.is_dataclass(schema):
        allowed = [f.name for f in dataclasses.fields(schema)]
        unknown = [str(k) for k in node if str(k) not in allowed]
        if unknown:
            where = f"{path}.{unknown[0]}" if path else unknown[0]
            raise ConfigError(
                f"{where}: unknown config key; {path or 'the top level'} has the keys {allowed}"
            )
    for key in node:
        name = str(key)
        check_no_unknown_keys(node._get_node(name), path=f"{path}.{name}" if path else name)
