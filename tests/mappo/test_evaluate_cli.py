"""`python -m mappo.evaluate`: the config and its checks (in process, through Hydra's compose),
an offline wandb run holding the tables, and the command end to end with a checkpoint team,
failing cleanly on a bad key, a bad checkpoint and a bad simulator; on the RoboCup server
(skipped without rcssserver) a checkpoint against the rcss naive team."""

from __future__ import annotations

import csv
import dataclasses
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import DictConfig, OmegaConf
from PIL import Image
from specs import small_spec

from football_env.params import EnvParams
from mappo import evaluate as E
from mappo.algorithm.learner import Learner
from mappo.config.learning import NetworkConfig
from mappo.config.schema import ConfigError
from mappo.config.simulator import SimulatorConfig
from mappo.evaluation.analysis import plots, report
from mappo.evaluation.analysis.heatmaps import figure_pixels
from mappo.evaluation.contestants import Contestant, TeamError, TeamSpec
from mappo.logs.wandb_reader import read_run
from mappo.loop.checkpoint import save_checkpoint, with_config

NET = NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8)
SMALL = ("team_size=2", "games=4", "batch=2", "env.episode_length=30", "progress=false")


@pytest.fixture(scope="module")
def hydra_context() -> Iterator[None]:
    E.register()
    with initialize_config_dir(config_dir=str(E.CONFIG_DIR), version_base="1.3"):
        yield


def composed(*overrides: str) -> DictConfig:
    return compose(E.CONFIG_NAME, overrides=list(overrides))


def settings(*overrides: str) -> E.EvaluateSettings:
    return E.build(composed(*overrides), out="/nonexistent/out")


def test_the_defaults_are_the_papers_tournament(hydra_context: None) -> None:
    s = settings()
    assert [t.label for t in s.teams] == ["random", "naive", "teamwork"]
    assert (s.games, s.batch, s.workers, s.reference) == (500, 250, 0, "naive")
    assert settings("teams=[teamwork,random]").reference == "teamwork"  # no naive: the first
    assert s.params.team_sizes == (11, 11)
    assert s.params.episode_length == 400
    assert not s.params.shaping
    assert s.logger.mode == "disabled"
    assert s.out == Path("/nonexistent/out")
    # the default output folder is Hydra's run folder under outputs/evaluate/
    assert str(composed().out).startswith("outputs/evaluate/")


def test_overrides(hydra_context: None, tmp_path: Path) -> None:
    s = settings(
        f"teams=[naive,teamwork,mine:{tmp_path}@nearest3]",
        "team_size=2",
        "env.spawn=random",
        "reference=teamwork",
        "logger=wandb_offline",
    )
    assert s.teams[2] == TeamSpec("mine", str(tmp_path), 3)
    assert s.params.team_sizes == (2, 2)
    assert s.params.spawn == "random"
    assert s.reference == "teamwork"
    assert s.logger.mode == "offline"


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (("games=0",), "games must be an integer >= 1"),
        (("batch=0",), "batch must be an integer >= 1"),
        (("workers=-1",), "workers must be an integer >= 0"),
        (("team_size=12",), "team_size: .*outside 1..11"),
        (("env.episode_length=0",), "env.episode_length"),
        (("teams=[random,teamwork]", "reference=naive"), "reference: 'naive' is not one of"),
        (("teams=[naive,naive]",), "teams: team label 'naive' appears twice"),
        (("teams=[naive]",), "at least two teams"),
        (("teams=[naive,foo]",), "teams: team 'foo'.*not one of the handcrafted teams"),
        (("+bogus=1",), "bogus: unknown config key"),
        (("simulator.name=bogus",), "simulator.name: SimulatorConfig.name must be one of"),
        (("simulator.name=rcss", "simulator.vision=x"), "simulator.vision: vision must be one"),
        (("+simulator.speed=2",), "simulator.speed: unknown config key"),
        (
            ("teams=[rcss_naive,naive]",),
            r"teams: team 'rcss_naive': the rcss naive team and external teams \(ext=\) play "
            r"on the RoboCup server only: set simulator\.name=rcss",
        ),
    ],
)
def test_bad_values_name_their_key(
    hydra_context: None, overrides: tuple[str, ...], message: str
) -> None:
    with pytest.raises(ConfigError, match=message):
        settings(*overrides)


def test_the_simulator_key(hydra_context: None, tmp_path: Path) -> None:
    assert settings().simulator == SimulatorConfig()  # football_env
    server = tmp_path / "rcssserver"  # only its presence is checked here
    server.write_text("#!/bin/sh\n")
    server.chmod(0o755)
    rcss = ("simulator.name=rcss", f"simulator.binary={server}", "simulator.vision=cone")
    s = settings(*rcss, "teams=[rcss_naive,naive]")
    assert s.simulator == SimulatorConfig(name="rcss", binary=str(server), vision="cone")
    with pytest.raises(ConfigError, match=r"^simulator\.binary: no rcssserver at '/no/rcssserver'"):
        settings("simulator.name=rcss", "simulator.binary=/no/rcssserver")
    assert s.teams[0] == TeamSpec("rcss_naive", "rcss_naive")


SERVER_RULES = EnvParams.rcss(2, kick_aim="goal")  # a policy trained for the server


def test_the_games_follow_the_rules_the_policies_trained_under(hydra_context: None) -> None:
    bots = [Contestant("naive", "naive"), Contestant("random", "random")]
    s = settings("env.episode_length=100")
    assert E.teams_params(s, bots) == s.params  # the paper's physics, kicks ahead
    assert (s.params.physics, s.params.kick_aim) == ("paper", "ahead")
    mine = Contestant("mine", "naive", trained_on=SERVER_RULES)  # `who`: any team here
    params = E.teams_params(s, [*bots, mine])
    assert (params.physics, params.kick_aim, params.pitch_length) == ("rcss", "goal", 105.0)
    assert (params.team_sizes, params.episode_length) == ((11, 11), 100)  # the rest as set
    # rules given in `env` come first, and must make a game
    given = settings("env.physics=rcss", "env.kick_aim=ahead")
    assert (given.params.physics, given.params.goal_width) == ("rcss", 14.02)
    assert E.teams_params(given, [mine]).kick_aim == "ahead"
    with pytest.raises(
        ConfigError, match=r"env.physics, env.kick_aim: kick_aim 'goal' .* physics 'rcss'"
    ):
        E.teams_params(settings("env.physics=paper"), [mine])


def test_policies_trained_under_different_rules_do_not_meet_unless_told(
    hydra_context: None,
) -> None:
    paper = Contestant("paper", "naive", trained_on=EnvParams.for_team_size(2))
    server = Contestant("server", "naive", trained_on=SERVER_RULES)
    differ = r"\(physics 'paper' vs 'rcss', kick_aim 'ahead' vs 'goal'\)"
    with pytest.raises(
        TeamError, match=rf"'paper' and 'server' trained under different rules {differ}"
    ):
        E.teams_params(settings(), [paper, server])
    told = settings("env.physics=rcss", "env.kick_aim=goal")
    assert E.teams_params(told, [paper, server]) == told.params


@pytest.mark.parametrize(
    "override", ["gamez=3", "games=many", "env.spawnn=random", "simulator.kick_power=hard"]
)
def test_hydra_rejects_unknown_keys_and_wrong_types(hydra_context: None, override: str) -> None:
    with pytest.raises(ConfigCompositionException):
        composed(override)


def test_an_offline_wandb_run_holds_the_tables(
    hydra_context: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("WANDB_DATA_DIR", "unset-by-test")  # WandbLogger points it at its run
    monkeypatch.setenv("WANDB_SILENT", "true")
    cfg = composed(*SMALL, "teams=[random,naive]", "logger=wandb_offline")
    s = E.build(cfg, out=tmp_path)
    result = E.evaluate_teams(s, config=OmegaConf.to_container(cfg, resolve=True))  # type: ignore[arg-type]
    assert result.record("naive", "random").games == 4
    assert (tmp_path / report.OUTCOMES_CSV).is_file()
    run = read_run(tmp_path)
    logged = {key for row in run.history for key in row}
    assert {E.OUTCOMES_TABLE, E.WDL_TABLE, E.TEAM_METRICS_TABLE, E.METRICS_TABLE} <= logged
    assert E.IMAGE_PREFIX + "outcomes" in logged
    assert run.config["teams"] == ["random", "naive"]


# -- the command -----------------------------------------------------------------------


def run_cli(cwd: Path, *overrides: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mappo.evaluate", *overrides],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "WANDB_MODE": "offline", "WANDB_SILENT": "true"},
    )


def test_the_command_plays_a_checkpoint_against_the_bots(tmp_path: Path) -> None:
    save_small_checkpoint(tmp_path / "ckpt")
    out = tmp_path / "out"
    done = run_cli(
        tmp_path,
        *SMALL,
        "progress=true",
        f"teams=[random,naive,small:{tmp_path / 'ckpt'}@nearest1]",
        f"out={out}",
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "| small |" in done.stdout  # the matrix is printed
    assert "games" in done.stderr  # the progress bar
    with (out / report.OUTCOMES_CSV).open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["", "random", "naive", "small"]
    assert [row[0] for row in rows[1:]] == ["random", "naive", "small"]
    for i, row in enumerate(rows[1:]):
        assert row[i + 1] == ""  # the diagonal
        for j, cell in enumerate(row[1:]):
            if j != i:
                assert float(cell) + float(rows[j + 1][i + 1]) == pytest.approx(1.0)
    with Image.open(out / report.OUTCOMES_PNG) as image:
        assert image.size == plots.matrix_pixels(3)
    with Image.open(out / "positions_small.png") as image:
        assert image.size == figure_pixels(2)
    assert (out / ".hydra" / "config.yaml").is_file()
    assert not (out / "wandb").exists()  # the logger is off by default
    assert not (tmp_path / "outputs").exists()  # nothing outside `out`


def test_the_command_fails_cleanly(tmp_path: Path) -> None:
    bad_key = run_cli(tmp_path, "gamez=3", f"out={tmp_path / 'a'}")
    assert bad_key.returncode != 0
    assert "gamez" in bad_key.stderr
    assert not (tmp_path / "a" / report.OUTCOMES_CSV).exists()

    broken = tmp_path / "broken.pt"
    torch.save({"not": "a checkpoint"}, broken)
    bad_checkpoint = run_cli(
        tmp_path, *SMALL, f"teams=[naive,bad:{broken}]", f"out={tmp_path / 'b'}"
    )
    assert bad_checkpoint.returncode == 1
    lines = bad_checkpoint.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("checkpoint error: team 'bad': ")
    assert "is not a football-marl/checkpoint file" in lines[0]
    assert not (tmp_path / "b" / report.OUTCOMES_CSV).exists()

    bad_simulator = run_cli(tmp_path, *SMALL, "simulator.name=gazebo", f"out={tmp_path / 'c'}")
    assert bad_simulator.returncode == 1
    assert bad_simulator.stderr.strip().splitlines() == [
        "config error: simulator.name: SimulatorConfig.name must be one of "
        "('football_env', 'rcss'), got 'gazebo'"
    ]


def save_small_checkpoint(path: Path) -> Path:
    """A random-init checkpoint of the small network, "trained" at 1v1."""
    learner = Learner(small_spec(network=NET), device="cpu")
    config = {"network": dataclasses.asdict(NET), "env": {"team_sizes": [1, 1]}}
    save_checkpoint(path, 2, with_config({"learner": learner.state_dict()}, config))
    return path


@pytest.mark.skipif(shutil.which("rcssserver") is None, reason="rcssserver is not on PATH")
def test_the_command_plays_a_checkpoint_against_rcss_naive_on_the_server(tmp_path: Path) -> None:
    checkpoint = save_small_checkpoint(tmp_path / "ckpt")
    out = tmp_path / "out"
    done = run_cli(
        tmp_path,
        "simulator.name=rcss",
        "team_size=1",
        "games=2",
        "batch=1",  # one server at a time
        "env.episode_length=100",
        "progress=false",
        f"teams=[rcss_naive,mine:{checkpoint}]",
        "reference=rcss_naive",
        f"out={out}",
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "2 games per pairing on rcss" in done.stdout
    with (out / report.WDL_CSV).open(newline="") as f:
        rows = list(csv.DictReader(f))
    wdl = {(row["team"], row["opponent"]): row for row in rows}
    naive, mine = wdl["rcss_naive", "mine"], wdl["mine", "rcss_naive"]
    assert int(naive["games"]) == int(naive["wins"]) + int(naive["draws"]) + int(naive["losses"])
    assert int(naive["games"]) == 2
    # the same games from both sides
    assert (naive["wins"], naive["draws"]) == (mine["losses"], mine["draws"])
    with Image.open(out / "positions_rcss_naive.png") as image:  # heatmaps on the server too
        assert image.size == figure_pixels(1)
    assert (out / report.TEAM_METRICS_CSV).is_file()
