"""The model zoo: trained teams that ship with the package, named `zoo:<name>` wherever a
team is named (tournaments and `mappo.evaluate`, `run.eval_opponents`, `init_from=`).

    python -m mappo.zoo                      # name, team size, method, wall clock, scores
    python -m mappo.evaluate team_size=11 'teams=[naive,zoo:11v11]' games=200
    python -m mappo.train experiment=laptop_11v11 init_from=zoo:2v2

A zoo team is a checkpoint file of the learner's weights only (policy, critic, value
normaliser: `init_from` needs all three), the network and env it trained with, and a card:
how it was trained (`method`, `command`), for how long (`minutes` of wall clock) and its
tournament scores. `zoo:2v2` and `zoo:11v11` are aliases of the strongest team of each size
(`ALIASES_FILE`). Maintainers add a team from a training checkpoint:

    python -m mappo.zoo export paper_11v11_polyak_s0 <run folder> --method "..." \\
        --command "python -m mappo.train ..." --score naive=0.97/200 --alias 11v11
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mappo.loop.checkpoint import (
    CONFIG_KEY,
    CheckpointError,
    checkpoint_file,
    load_checkpoint,
    save_checkpoint,
)

ZOO_DIR = Path(__file__).resolve().parent / "zoo_teams"
ALIASES_FILE = ZOO_DIR / "aliases.json"  # {"2v2": "<name>", "11v11": "<name>"}
PREFIX = "zoo:"
CARD_KEY = "zoo"  # the card in a zoo file
WEIGHT_KEYS = ("policy", "critic", "value_norm")  # of the learner's state, what a team keeps
_NAME = re.compile(r"^[a-z0-9][a-z0-9_]*$")


class ZooError(ValueError):
    """An unknown zoo name, or a zoo file that cannot be read."""


@dataclass(frozen=True)
class ZooTeam:
    """A zoo team's card."""

    name: str
    path: Path
    team_size: int
    method: str  # how it was trained, in words
    command: str  # the command that trains it
    minutes: float  # wall clock of training
    scores: dict[str, tuple[float, int]]  # opponent -> (score, games), tournaments at its size
    aliases: tuple[str, ...] = ()


def is_zoo(text: str) -> bool:
    return text.startswith(PREFIX)


def zoo_path(text: str) -> Path:
    """The file of `zoo:<name or alias>`; a `ZooError` naming the known teams otherwise."""
    name = text.removeprefix(PREFIX)
    name = _aliases().get(name, name)
    path = ZOO_DIR / f"{name}.pt"
    if not _NAME.match(name) or not path.is_file():
        known = sorted([*(t.name for t in teams()), *_aliases()])
        raise ZooError(f"{text!r} is not a zoo team; the zoo has {known} (python -m mappo.zoo)")
    return path


def resolve(source: str) -> str:
    """`source` with a `zoo:` name replaced by its file's path; anything else as it is."""
    return str(zoo_path(source)) if is_zoo(source) else source


def teams() -> list[ZooTeam]:
    """Every team in the zoo, by name."""
    aliases: dict[str, list[str]] = {}
    for alias, name in _aliases().items():
        aliases.setdefault(name, []).append(alias)
    found = []
    for path in sorted(ZOO_DIR.glob("*.pt")):
        card = _card(path)
        found.append(
            ZooTeam(
                name=path.stem,
                path=path,
                team_size=int(card["team_size"]),
                method=str(card["method"]),
                command=str(card["command"]),
                minutes=float(card["minutes"]),
                scores={k: (float(v[0]), int(v[1])) for k, v in card["scores"].items()},
                aliases=tuple(sorted(aliases.get(path.stem, []))),
            )
        )
    return found


def _card(path: Path) -> Mapping[str, Any]:
    try:
        card = load_checkpoint(path).get(CARD_KEY)
    except CheckpointError as error:
        raise ZooError(f"zoo file {path.name}: {error}") from None
    if not isinstance(card, dict):
        raise ZooError(f"zoo file {path.name} has no card ({CARD_KEY!r})")
    return card


def _aliases() -> dict[str, str]:
    return json.loads(ALIASES_FILE.read_text()) if ALIASES_FILE.is_file() else {}


def export(
    source: str | Path,
    name: str,
    *,
    method: str,
    command: str,
    scores: Mapping[str, tuple[float, int]],
    aliases: Sequence[str] = (),
    directory: Path = ZOO_DIR,
) -> Path:
    """Write the zoo file `<directory>/<name>.pt` from a training checkpoint (a file, a
    `checkpoints/` folder or a run folder); `aliases` point at it from then on."""
    if not _NAME.match(name):
        raise ZooError(f"zoo name {name!r}: lowercase letters, digits and _ only")
    source = Path(source)
    if source.is_dir() and (source / "checkpoints").is_dir():
        source = source / "checkpoints"
    content = load_checkpoint(source)
    config = content.get(CONFIG_KEY)
    if not isinstance(config, dict) or "network" not in config or "env" not in config:
        raise ZooError(f"{source}: the checkpoint has no run config with its network and env")
    learner = content["learner"]
    team_size = int(config["env"]["team_sizes"][0])
    card = {
        "team_size": team_size,
        "method": method,
        "command": command,
        "minutes": round(float(content.get("seconds", 0.0)) / 60.0, 1),
        "scores": {k: [float(s), int(g)] for k, (s, g) in scores.items()},
        "source": str(checkpoint_file(source, content)),
    }
    payload = {
        "learner": {key: learner[key] for key in WEIGHT_KEYS},
        CONFIG_KEY: {"network": config["network"], "env": config["env"]},
        CARD_KEY: card,
    }
    directory.mkdir(parents=True, exist_ok=True)
    written = save_checkpoint(directory, int(content["iteration"]), payload, keep=0)
    path = directory / f"{name}.pt"
    written.replace(path)
    if aliases:
        table_file = directory / ALIASES_FILE.name
        table = json.loads(table_file.read_text()) if table_file.is_file() else {}
        table.update({alias: name for alias in aliases})
        table_file.write_text(json.dumps(table, indent=2, sort_keys=True) + "\n")
    return path


def format_table(found: Sequence[ZooTeam]) -> str:
    """A Markdown table of the zoo's cards."""
    lines = [
        "| team | size | method | wall clock | tournament scores (games) |",
        "|---|---:|---|---:|---|",
    ]
    for team in found:
        names = ", ".join([f"zoo:{team.name}", *(f"zoo:{a}" for a in team.aliases)])
        scores = ", ".join(f"{k} {s:.3f} ({g})" for k, (s, g) in team.scores.items())
        lines.append(
            f"| {names} | {team.team_size}v{team.team_size} | {team.method} "
            f"| {team.minutes:.0f} min | {scores} |"
        )
    return "\n".join(lines)


def _score(text: str) -> tuple[str, tuple[float, int]]:
    match = re.match(r"^([^=]+)=([0-9.]+)/(\d+)$", text)
    if match is None:
        raise argparse.ArgumentTypeError(f"expected opponent=score/games, got {text!r}")
    return match[1], (float(match[2]), int(match[3]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m mappo.zoo", description=__doc__.split("\n\n")[0]
    )
    commands = parser.add_subparsers(dest="command")
    add = commands.add_parser("export", help="add a team from a training checkpoint")
    add.add_argument("name")
    add.add_argument("source", help="a checkpoint file, checkpoints/ folder or run folder")
    add.add_argument("--method", required=True)
    add.add_argument("--command", dest="train_command", required=True)
    add.add_argument("--score", type=_score, action="append", default=[])
    add.add_argument("--alias", action="append", default=[])
    args = parser.parse_args(argv)
    try:
        if args.command == "export":
            path = export(
                args.source,
                args.name,
                method=args.method,
                command=args.train_command,
                scores=dict(args.score),
                aliases=args.alias,
            )
            print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")
        else:
            print(format_table(teams()))
    except (ZooError, CheckpointError) as error:
        sys.exit(f"zoo error: {error}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
