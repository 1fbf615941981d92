"""The model zoo: a training checkpoint exported as a zoo team keeps its weights and card;
`zoo:<name>` and its aliases name it wherever a team is named."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import pytest
import torch
from specs import small_spec

from football_env.params import EnvParams
from mappo import zoo
from mappo.algorithm.learner import Learner
from mappo.config.learning import NetworkConfig
from mappo.evaluation.contestants import TeamError, load_contestant, parse_team
from mappo.loop.checkpoint import load_checkpoint, load_policy, save_checkpoint, with_config

NET = NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=16)


@pytest.fixture
def shelf(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty zoo in `tmp_path/zoo` with one training run's checkpoint beside it."""
    directory = tmp_path / "zoo"
    monkeypatch.setattr(zoo, "ZOO_DIR", directory)
    monkeypatch.setattr(zoo, "ALIASES_FILE", directory / "aliases.json")
    torch.manual_seed(3)
    learner = Learner(small_spec(network=NET), device="cpu")
    config = {"network": asdict(NET), "env": asdict(EnvParams.for_team_size(2)), "seed": 0}
    state = with_config({"learner": learner.state_dict(), "seconds": 1260.0}, config)
    save_checkpoint(tmp_path / "run" / "checkpoints", 42, state)
    return tmp_path


def exported(shelf: Path) -> Path:
    return zoo.export(
        shelf / "run",
        "tiny_2v2",
        method="paper method, polyak",
        command="python -m mappo.train experiment=laptop_paper_2v2",
        scores={"naive": (0.9, 200), "teamwork": (0.8, 200)},
        aliases=["2v2"],
        directory=shelf / "zoo",
    )


def test_an_exported_team_keeps_the_weights_the_card_and_no_training_state(shelf: Path) -> None:
    path = exported(shelf)
    assert path == shelf / "zoo" / "tiny_2v2.pt"
    assert [p.name for p in (shelf / "zoo").iterdir()] == sorted(["aliases.json", "tiny_2v2.pt"])
    content = load_checkpoint(path)
    source = load_checkpoint(shelf / "run" / "checkpoints")
    assert set(content["learner"]) == {"policy", "critic", "value_norm"}  # no optimisers
    for key, value in source["learner"]["policy"].items():
        assert torch.equal(content["learner"]["policy"][key], value)
    assert content["iteration"] == 42
    (team,) = zoo.teams()
    assert team.name == "tiny_2v2"
    assert team.team_size == 2
    assert team.minutes == 21.0  # 1,260 s of the run's clock
    assert team.scores == {"naive": (0.9, 200), "teamwork": (0.8, 200)}
    assert team.aliases == ("2v2",)
    table = zoo.format_table([team])
    assert "| zoo:tiny_2v2, zoo:2v2 | 2v2 | paper method, polyak | 21 min |" in table
    assert "naive 0.900 (200)" in table


def test_a_zoo_name_or_alias_is_a_team_wherever_teams_are_named(shelf: Path) -> None:
    path = exported(shelf)
    assert zoo.zoo_path("zoo:2v2") == zoo.zoo_path("zoo:tiny_2v2") == path
    assert parse_team("zoo:2v2") == parse_team("zoo:2v2")
    assert parse_team("zoo:2v2").label == "zoo:2v2"
    assert parse_team("zoo:2v2").source == str(path)
    assert parse_team("mine:zoo:2v2").label == "mine"
    assert parse_team("zoo:2v2@nearest3").nearest == 3
    team = load_contestant(parse_team("zoo:2v2"))
    restored = load_policy(path).policy
    assert not isinstance(team.who, str)
    for key, value in restored.state_dict().items():
        assert torch.equal(team.who.state_dict()[key], value)
    # init_from: the learner's weights, as from a training checkpoint
    Learner(small_spec(network=NET), device="cpu", init=load_checkpoint(path)["learner"])


def test_an_unknown_zoo_name_is_one_line_naming_the_zoo(shelf: Path) -> None:
    exported(shelf)
    with pytest.raises(
        TeamError, match=r"'zoo:nope' is not a zoo team; the zoo has \['2v2', 'tiny_2v2'\]"
    ):
        parse_team("zoo:nope")
    with pytest.raises(zoo.ZooError, match="lowercase"):
        zoo.export(shelf / "run", "Bad-Name", method="", command="", scores={})


def test_the_shipped_zoo_is_small_and_every_card_reads() -> None:
    files = list(zoo.ZOO_DIR.glob("*.pt")) if zoo.ZOO_DIR.is_dir() else []
    assert sum(p.stat().st_size for p in files) < 10 * 1024 * 1024
    for team in zoo.teams():
        assert team.team_size in (1, 2, 5, 11)
        assert team.scores, team.name
        assert load_policy(team.path).policy is not None
    for alias, name in zoo._aliases().items():
        assert zoo.zoo_path(f"zoo:{alias}") == zoo.ZOO_DIR / f"{name}.pt"
