"""Tournament team entries: parsing `[label=]source[@nearestK]`, checking and loading them.

    spec = parse_team("league=outputs/run@nearest3")  # TeamSpec("league", "outputs/run", 3)
    contestant = load_contestant(spec)  # the run's latest checkpoint's policy, ready to play

`source` is a handcrafted team (`random`, `naive`, `teamwork`; on the RoboCup server also
`rcss_naive`, the rcss naive team that the server env plays from its own messages,
`rcss_bridge.env.config.RCSS_TEAMS`, and external RoboCup teams, `ext=/path/to/start.sh`,
programs of their own such as helios-base that the env launches,
`rcss_bridge.server.external`) or a checkpoint file or folder (a training run's output folder
means its `checkpoints/`) or a team of the model zoo, `zoo:<name>` (`mappo.zoo`); the
label names the team in every table (default: the whole text; `helios:ext=/opt/h/start.sh`);
`@nearestK` shows the team only the K other players nearest the ball
(`mappo.evaluation.filters`). On the Hydra command line `=` inside a list needs quotes, so
`label:source` means the same. A checkpoint plays at the tournament's team size whatever size
it was trained at (the attention networks take any number of players). A training run's
`run.eval_opponents` takes the same entries, and `init`: the team of its `init_from=`.

Bad entries raise `TeamError` (a `ValueError`) with one message naming the entry.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from football_env.params import EnvParams
from football_env.teams import TEAM_REGISTRY
from mappo import zoo
from mappo.algorithm.players import SERVER_ONLY, check_action_size
from mappo.config.simulator import BOTS_PLAY_SIMPLE, FOOTBALL_ENV, SimulatorConfig
from mappo.loop.checkpoint import load_policy
from mappo.networks.policy import ACTION_SIZE, Policy
from rcss_bridge.env.config import RCSS_TEAMS, rcss_script
from rcss_bridge.server.external import absolute, check_script, external_script

log = logging.getLogger(__name__)

_LABEL_SEPARATORS = ("=", ":")
_NEAREST = re.compile(r"^(?P<source>.*)@nearest(?P<k>\d+)$")


class TeamError(ValueError):
    """A team entry that names no handcrafted team and no checkpoint, or a bad option."""


@dataclass(frozen=True)
class TeamSpec:
    """One entry of a tournament's `teams`, as written."""

    label: str
    source: str  # a handcrafted team name or a checkpoint path
    nearest: int | None = None  # show only this many other players (nearest the ball)

    @property
    def is_bot(self) -> bool:
        """A handcrafted team (football_env's, `RCSS_TEAMS` or an external team), not a
        checkpoint."""
        return self.source in TEAM_REGISTRY or rcss_script(self.source) is not None


def parse_team(text: str) -> TeamSpec:
    """`[label=]source[@nearestK]` (or `label:source`): "naive" -> TeamSpec("naive", "naive"),
    "league=runs/a@nearest3" -> TeamSpec("league", "runs/a", 3)."""
    entry = text.strip()
    if external_script(entry) is not None:  # `ext=PATH`, no label: the `=` is not one
        return TeamSpec(label=entry, source=absolute(entry))
    cuts = [i for i in (entry.find(sep) for sep in _LABEL_SEPARATORS) if i >= 0]
    label, rest = (entry[: min(cuts)], entry[min(cuts) + 1 :]) if cuts else (None, entry)
    if zoo.is_zoo(entry):  # `zoo:NAME`, no label: the `:` is not one
        label, rest = entry.partition("@")[0], entry
    match = _NEAREST.match(rest)
    source, nearest = (match["source"], int(match["k"])) if match else (rest, None)
    if label is not None and not label.strip():
        raise TeamError(f"team {text!r}: the label before {entry[min(cuts)]!r} is empty")
    if not source:
        raise TeamError(f"team {text!r} names no team or checkpoint")
    try:
        source = zoo.resolve(source)
    except zoo.ZooError as error:
        raise TeamError(f"team {text!r}: {error}") from None
    return TeamSpec(
        label=entry if label is None else label.strip(), source=absolute(source), nearest=nearest
    )


@dataclass(frozen=True)
class Contestant:
    """A team ready to play: a bot name or a restored policy."""

    label: str
    who: Policy | str
    nearest: int | None = None
    trained_on: EnvParams | None = None  # a checkpoint's training env, when it recorded one


def load_contestant(spec: TeamSpec) -> Contestant:
    """The bot or the checkpoint's policy of `spec`; `TeamError` or `CheckpointError`."""
    check_source(spec)
    if spec.is_bot:
        return Contestant(spec.label, spec.source, spec.nearest)
    path = Path(spec.source)
    if path.is_dir() and (path / "checkpoints").is_dir():
        path = path / "checkpoints"  # a training run's output folder
    trained = load_policy(path)
    if trained.env is not None:
        log.info(
            "%s: %s (iteration %d), trained at %dv%d",
            spec.label,
            trained.path,
            trained.iteration,
            *trained.env.team_sizes,
        )
    return Contestant(spec.label, trained.policy, spec.nearest, trained.env)


RULES = ("physics", "kick_aim")  # what a policy's observations and actions mean (EnvParams)


def team_rules(contestants: Sequence[Contestant]) -> dict[str, Any]:
    """The rules (`RULES`) that the policies among `contestants` trained under, from their
    checkpoints (empty when none recorded its env); `TeamError` when two differ: a policy
    trained in the paper's physics reads the server's units wrongly, and one trained with
    kicks at the goal does not aim."""
    rules: dict[str, Any] = {}
    first = ""
    for contestant in contestants:
        if contestant.trained_on is None:
            continue
        mine = {key: getattr(contestant.trained_on, key) for key in RULES}
        if not rules:
            rules, first = mine, contestant.label
        elif mine != rules:
            differ = ", ".join(
                f"{k} {rules[k]!r} vs {mine[k]!r}" for k in RULES if mine[k] != rules[k]
            )
            raise TeamError(
                f"teams {first!r} and {contestant.label!r} trained under different rules "
                f"({differ}); give env.physics= and env.kick_aim= to play them under one"
            )
    return rules


INIT_TEAM = "init"  # an evaluation opponent: the team of the run's `init_from=`


def with_init_team(entries: Sequence[str], *, init_from: str | Path | None) -> tuple[str, ...]:
    """`entries` with each `[label=]init` made the checkpoint the run started from
    (`label=<init_from>`, label `init` by default), or left out when it starts from scratch:
    a preset can evaluate against its starting team and still run without one."""
    out = []
    for entry in entries:
        spec = parse_team(entry)
        if spec.source != INIT_TEAM:
            out.append(entry)
        elif init_from is not None:
            out.append(f"{spec.label}={init_from}")
        else:
            log.info("evaluation opponent %r left out: the run has no init_from", spec.label)
    return tuple(out)


def eval_opponents(
    entries: Sequence[str], simulator: SimulatorConfig = FOOTBALL_ENV
) -> list[TeamSpec]:
    """The checked specs of a run's `run.eval_opponents`: entries as in a tournament (a bot,
    or `label=checkpoint`, e.g. the team an `init_from=` run started from), each label once,
    no `@nearestK` (a training run's evaluation plays full information); `TeamError`."""
    specs = [parse_team(entry) for entry in entries]
    for spec in specs:
        if spec.nearest is not None:
            raise TeamError(f"team {spec.label!r}: @nearest{spec.nearest} is for tournaments")
        check_source(spec)
        check_simulator(spec, simulator)
    check_unique_labels([spec.label for spec in specs])
    return specs


def load_eval_opponents(
    entries: Sequence[str], simulator: SimulatorConfig = FOOTBALL_ENV
) -> list[Contestant]:
    """`eval_opponents` loaded: bots by name, checkpoints as their policies."""
    teams = [load_contestant(spec) for spec in eval_opponents(entries, simulator)]
    for team in teams:
        check_contestant(team, simulator)
    return teams


def check_contestant(contestant: Contestant, simulator: SimulatorConfig) -> None:
    """`TeamError` for a team that cannot play on `simulator`: a bot as `check_simulator`
    says, a policy whose actions are not the simulator's (`action_mode`)."""
    who = contestant.who
    if isinstance(who, str):
        check_simulator(TeamSpec(contestant.label, who), simulator)
        return
    try:
        check_action_size(who, simulator.action_size)
    except ValueError as error:
        raise TeamError(f"team {contestant.label!r}: {error}") from None


def check_source(spec: TeamSpec) -> None:
    """A handcrafted team, an external team's executable start script or an existing path
    (whether it holds a checkpoint is checked when it is loaded); `TeamError` otherwise."""
    script = external_script(spec.source)
    if script is not None:
        try:
            check_script(script)
        except ValueError as error:
            raise TeamError(f"team {spec.label!r}: {error}") from None
        return
    if not spec.is_bot and not Path(spec.source).exists():
        raise TeamError(
            f"team {spec.label!r}: {spec.source!r} is not one of the handcrafted teams "
            f"{[*TEAM_REGISTRY, *RCSS_TEAMS]} nor an external team (ext=/path/to/start.sh), and "
            "no checkpoint file or folder exists there"
        )


def check_simulator(spec: TeamSpec, simulator: SimulatorConfig) -> None:
    """`TeamError` for a server-only team (`rcss_naive`, `ext=`) off the server, and for a
    football_env bot in games of hybrid actions."""
    if rcss_script(spec.source) is not None and not simulator.on_server:
        raise TeamError(f"team {spec.label!r}: {SERVER_ONLY}")
    hybrid = simulator.action_size != ACTION_SIZE
    if hybrid and spec.source in TEAM_REGISTRY:
        raise TeamError(f"team {spec.label!r}: {spec.source!r} {BOTS_PLAY_SIMPLE}")


def check_labels(labels: Sequence[str]) -> None:
    """At least two teams, each label once."""
    if len(labels) < 2:
        raise TeamError(f"a tournament needs at least two teams, got {list(labels)}")
    check_unique_labels(labels)


def check_unique_labels(labels: Sequence[str]) -> None:
    """Each label once."""
    seen = set()
    for label in labels:
        if label in seen:
            raise TeamError(f"team label {label!r} appears twice; give each team its own label")
        seen.add(label)
