"""The Hydra config tree and its schemas: every option composes into valid real configs; wrong
keys, types, values and options fail at start with a message naming the key."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import typing
from collections.abc import Iterator
from pathlib import Path
from typing import Literal, Optional

import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException, MissingConfigException
from omegaconf import DictConfig

from football_env.params import EnvParams
from league import FixedConfig, LeagueConfig, PolyakConfig, SelfPlayConfig
from mappo.algorithm.curriculum import CurriculumConfig
from mappo.config import schema
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.schema import ConfigError, TrainSettings
from mappo.config.spec import RolloutConfig, RunConfig
from mappo.config.system import RaySystemConfig, SystemConfig
from mappo.logs.wandb_logger import WandbConfig
from mappo.train import CONFIG_DIR

GROUPS = ("env", "network", "opponent", "system", "logger", "experiment")


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONFIG_DIR / group).glob("*.yaml"))


def ray_available() -> bool:
    try:
        import mappo.distributed  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.fixture(scope="module")
def hydra_context() -> Iterator[None]:
    schema.register()
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base="1.3"):
        yield


def composed(*overrides: str) -> DictConfig:
    return compose("config", overrides=[*overrides, "out_dir=/nonexistent/out"])


@pytest.fixture
def fake_server(tmp_path: Path) -> Path:
    """An executable named rcssserver: building a config only checks that the binary exists."""
    server = tmp_path / "rcssserver"
    server.write_text("#!/bin/sh\n")
    server.chmod(0o755)
    return server


def settings(*overrides: str) -> TrainSettings:
    return schema.build(composed(*overrides))


# -- the tree --------------------------------------------------------------------------


def test_every_group_has_the_options_the_design_names():
    assert options("env") == [
        "11v11",
        "11v11_rcss",
        "1v1",
        "2v2",
        "2v2_rcss",
        "5v5",
        "rcss_11v11",
        "rcss_2v2",
    ]
    assert options("network") == ["attention", "feedforward"]
    assert options("opponent") == [
        "fixed",
        "league",
        "league_keep_first",
        "league_laptop",
        "league_mixed",
        "league_rcss",
        "league_rcss_keep_first",
        "polyak",
        "self_play",
    ]
    assert options("system") == ["cluster", "local", "ray_local"]
    assert options("logger") == ["disabled", "wandb_offline", "wandb_online"]
    assert set(options("experiment")) >= {
        "smoke",
        "paper_polyak",
        "paper_league",
        "ablation_self_play",
        "ablation_feedforward",
    }


@pytest.mark.parametrize(
    "override",
    [f"{group}={option}" for group in GROUPS if group != "experiment" for option in options(group)],
)
def test_every_group_option_composes_and_builds(hydra_context, override, fake_server):
    if override == "system=cluster" and not ray_available():
        with pytest.raises(ConfigError, match=r"system\.runner"):
            settings(override)
        return
    server = [f"simulator.binary={fake_server}"] if override.startswith("env=rcss") else []
    built = settings(override, *server)
    assert isinstance(built.spec.env, EnvParams)
    assert built.out_dir == Path("/nonexistent/out")


@pytest.mark.parametrize("preset", options("experiment"))
def test_every_preset_composes_and_builds(hydra_context, preset, fake_server):
    server = [f"simulator.binary={fake_server}"] if preset.startswith("rcss_") else []
    cfg = composed(f"experiment={preset}", *server)
    assert cfg.name == preset
    if cfg.system.runner == "ray" and not ray_available():
        with pytest.raises(ConfigError, match=r"system\.runner"):
            schema.build(cfg)
        return
    built = schema.build(cfg)
    assert built.iterations >= 10
    # laptop_11v11 also names `init`, the init_from team, left out when there is none
    two = ("naive", "teamwork")
    bots = {"laptop_11v11": two, "laptop_paper_2v2": two, "laptop_paper_11v11": two}.get(
        preset, ("random", "naive", "teamwork")
    )
    # the paper's section 5.5: hybrid actions, the server's team
    if preset in ("rcss_2v2_polyak", "rcss_11v11_polyak"):
        bots = ("rcss_naive",)
        assert built.spec.simulator.action_mode == "hybrid"
        assert built.spec.network.action_size == 11
        assert built.spec.env.episode_length == 400
        assert isinstance(built.spec.opponent, PolyakConfig)
    if preset.startswith("laptop_rcss_"):  # the server's physics, kicks at the goal, the chaser
        bots = ("chaser", "naive", "teamwork")  # and, at 11v11, `init` (none here)
        assert (built.spec.env.physics, built.spec.env.kick_aim) == ("rcss", "goal")
        assert "chaser" in built.spec.opponent.handcrafted
        assert built.spec.env.team_sizes == ((2, 2) if preset.endswith("2v2") else (11, 11))
        assert built.spec.opponent.keep_first == preset.endswith("11v11")
    if preset == "rcss_2v2_transfer":  # a football_env team: its actions, its league
        bots = ("rcss_naive",)  # and `init`, left out without init_from
        assert built.spec.simulator.action_mode == "simple"
        assert isinstance(built.spec.opponent, LeagueConfig)
        assert built.spec.opponent.keep_first
    assert built.spec.run.eval_opponents == bots


def test_the_defaults_are_the_code_defaults_and_the_papers(hydra_context):
    built = settings()
    assert built.spec.ppo == PPOConfig()  # clip 0.1, 5 epochs from the paper
    assert built.spec.ppo.clip == 0.1
    assert built.spec.ppo.epochs == 5
    assert built.spec.curriculum == CurriculumConfig()
    assert built.spec.network == NetworkConfig()
    assert built.spec.opponent == SelfPlayConfig()
    assert built.spec.env == EnvParams.for_team_size(1, spawn="random")
    assert built.system == SystemConfig()
    assert built.logger == WandbConfig()
    assert built.resume is None
    assert built.ray is None
    polyak = PolyakConfig(alpha=0.01, freeze_threshold=0.55)
    assert settings("opponent=polyak").spec.opponent == polyak
    assert settings("opponent=league").spec.opponent == LeagueConfig(snapshot_every=10, psi=2.0)
    assert settings("opponent=fixed").spec.opponent == FixedConfig(team="random")


def test_groups_set_what_they_promise(hydra_context):
    assert settings("env=11v11").spec.env.team_sizes == (11, 11)
    assert settings("env=11v11").spec.env.spawn == "formation"
    assert settings("env=2v2").spec.env.spawn == "random"
    assert settings("env=5v5").spec.env.team_sizes == (5, 5)
    assert settings("network=feedforward").spec.network.encoder == "feedforward"
    assert settings("logger=disabled").logger.mode == "disabled"
    assert settings("logger=wandb_online").logger.mode == "online"
    local = settings("system=local")
    assert local.system.runner == "local"
    assert local.ray is None
    cfg = composed("system=cluster")
    assert (cfg.system.runner, cfg.system.address, cfg.rollout.num_workers) == ("ray", "auto", 10)
    assert cfg.system.learner_gpu == "auto"


def test_rollout_keys_reach_the_rollout_config(hydra_context):
    built = settings(
        "rollout.num_workers=3",
        "rollout.games_per_worker=8",
        "rollout.fragment_length=100",
        "rollout.chunk_length=20",
        "rollout.both_sides=true",
        "run.eval_games=7",
    )
    assert built.spec.rollout == RolloutConfig(
        num_workers=3, games_per_worker=8, fragment_length=100, chunk_length=20, both_sides=True
    )
    assert built.spec.run == RunConfig(eval_games=7)


def test_smoke_is_small_and_paper_presets_are_11v11_on_ten_workers(hydra_context):
    smoke = settings("experiment=smoke")
    assert smoke.spec.env.team_sizes in ((1, 1), (2, 2))
    assert 10 <= smoke.iterations <= 30  # a few minutes on 2 cores
    assert smoke.spec.network.hidden_size <= 64
    assert smoke.system.runner == "ray"
    paper = ("paper_polyak", "paper_league", "ablation_self_play", "ablation_feedforward")
    for preset in (*paper, "rcss_11v11_polyak"):
        cfg = composed(f"experiment={preset}")
        assert list(cfg.env.team_sizes) == [11, 11]
        assert cfg.rollout.num_workers == 10
        assert cfg.system.runner == "ray"
        assert cfg.system.learner_gpu == "auto"
        assert cfg.rollout.fragment_length == 400
        assert (cfg.ppo.clip, cfg.ppo.epochs) == (0.1, 5)
    assert composed("experiment=paper_league").opponent.psi == 2.0
    assert composed("experiment=paper_polyak").opponent.alpha == 0.01
    assert composed("experiment=ablation_self_play").opponent.name == "self_play"
    assert composed("experiment=ablation_feedforward").network.encoder == "feedforward"


def training_bots(opponent: object) -> list[str]:
    """The handcrafted teams a built opponent scheme trains against."""
    if isinstance(opponent, FixedConfig):
        return [opponent.team]
    if isinstance(opponent, LeagueConfig):
        return list(opponent.handcrafted)
    return []


@pytest.mark.parametrize("preset", options("experiment"))
def test_every_preset_says_whether_it_trains_against_bots(hydra_context, preset, fake_server):
    text = (CONFIG_DIR / "experiment" / f"{preset}.yaml").read_text()
    (line,) = [ln for ln in text.splitlines() if ln.startswith("# Training opponents:")]
    cfg = composed(f"experiment={preset}", f"simulator.binary={fake_server}")
    cfg.system.runner = "local"  # the opponents do not depend on where the run is
    bots = training_bots(schema.build(cfg).spec.opponent)
    assert ("bots as well" in line or "the handcrafted bots" in line) == bool(bots), line
    assert ("own copies only" in line) == (not bots), line


@pytest.mark.parametrize("preset", ["laptop_paper_2v2", "laptop_paper_11v11"])
def test_the_paper_method_presets_train_from_scratch_by_self_play_only(hydra_context, preset):
    built = settings(f"experiment={preset}")
    assert built.spec.run.self_play_only
    assert built.init_from is None
    assert built.spec.curriculum == CurriculumConfig(threshold=0.75, window=100, count="all")
    assert set(built.spec.run.eval_opponents) >= {"naive", "teamwork"}
    for scheme in ("polyak", "league", "self_play"):  # the paper's arms, by config group
        assert (
            training_bots(settings(f"experiment={preset}", f"opponent={scheme}").spec.opponent)
            == []
        )
    for option, bots in [("fixed", "random"), ("league_mixed", "random', 'naive")]:
        with pytest.raises(ConfigError, match=rf"^opponent: \['{bots}'\] would be training"):
            settings(f"experiment={preset}", f"opponent={option}")
    free = settings(f"experiment={preset}", "opponent=fixed", "run.self_play_only=false")
    assert training_bots(free.spec.opponent) == ["random"]


def test_command_line_overrides_beat_the_preset(hydra_context):
    built = settings("experiment=smoke", "iterations=3", "env=2v2", "opponent=league")
    assert built.iterations == 3
    assert built.spec.env.team_sizes == (2, 2)
    assert isinstance(built.spec.opponent, LeagueConfig)


@pytest.mark.parametrize("preset", options("experiment"))
def test_every_preset_takes_every_opponent(hydra_context, preset):
    # presets set no opponent keys (only which option, in their defaults), so
    # `opponent=<any>` composes with each: the opponent options compose with one preset
    # below, and the other groups' options share one schema each
    assert "opponent" not in yaml.safe_load(
        (CONFIG_DIR / "experiment" / f"{preset}.yaml").read_text()
    )
    composed(f"experiment={preset}", "opponent=fixed")  # the schema with the fewest keys


@pytest.mark.parametrize("option", options("opponent"))
def test_every_opponent_option_composes(hydra_context, option):
    schemes = {
        "league_mixed": "league",
        "league_laptop": "league",
        "league_keep_first": "league",
        "league_rcss": "league",
        "league_rcss_keep_first": "league",
    }  # fmt: skip  (options that are another scheme's settings)
    assert composed("experiment=laptop_2v2", f"opponent={option}").opponent.name == schemes.get(
        option, option
    )


# -- the schemas mirror the real dataclasses --------------------------------------------


@pytest.mark.parametrize(
    ("real", "schema_type", "also"),
    [
        (EnvParams, schema.EnvSchema, ()),
        (NetworkConfig, schema.NetworkSchema, ()),
        (PPOConfig, schema.PPOSchema, ()),
        (CurriculumConfig, schema.CurriculumSchema, ()),
        (SystemConfig, schema.SystemSchema, RaySystemConfig),
        (WandbConfig, schema.LoggerSchema, ()),
        (RolloutConfig, schema.RolloutSchema, ()),
        (RunConfig, schema.RunSchema, ()),
        (LeagueConfig, schema.OPPONENT_SCHEMAS["league"], ()),
        (PolyakConfig, schema.OPPONENT_SCHEMAS["polyak"], ()),
    ],
)
def test_schema_has_every_field_and_default_of_its_dataclass(real, schema_type, also):
    """Every field of `real` but those set from other keys, and those of the other
    dataclass its group also configures (`also`), each once."""

    def defaults(cls: type) -> dict:
        return {
            f.name: f.default if f.default is not dataclasses.MISSING else f.default_factory()
            for f in dataclasses.fields(cls)
        }

    expected = {**defaults(real), **(defaults(also) if also else {})}
    for derived in schema.DERIVED_FIELDS.get(real, ()):
        del expected[derived]
    got = {f.name: f.default for f in dataclasses.fields(schema_type) if f.name != "name"}
    assert got == expected


def test_a_key_that_moved_is_a_one_line_error_naming_the_new_one(tmp_path):
    for old, new in schema.MOVED_KEYS.items():
        assert schema.moved_key(["seed=1", f"+{old}=8,16"]) == f"{old} is now {new} ({new}=8,16)"
    assert schema.moved_key(["rollout.num_workers=2", "system.runner=ray"]) is None
    done = subprocess.run(  # the command line, before Hydra composes
        [sys.executable, "-m", "mappo.train", "system.games_per_worker=8", "iterations=1"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 1
    assert done.stderr.strip() == (
        "config error: system.games_per_worker is now rollout.games_per_worker "
        "(rollout.games_per_worker=8)"
    )
    assert list(tmp_path.iterdir()) == []  # no run folder


def test_omegaconf_types_of_the_annotations():
    assert schema._omegaconf_type(Literal["a", "b"]) is str
    assert schema._omegaconf_type(int | None) == Optional[int]  # noqa: UP045
    assert schema._omegaconf_type(tuple[str, ...]) == typing.Tuple[str, ...]  # noqa: UP006
    assert schema._omegaconf_type(tuple[int, int]) == typing.Tuple[int, int]  # noqa: UP006
    assert schema._omegaconf_type(float) is float
    with pytest.raises(TypeError, match="no OmegaConf type"):
        schema._omegaconf_type(dict[str, int])


def test_opponent_schemas_carry_their_name():
    for name, node in schema.OPPONENT_SCHEMAS.items():
        assert node().name == name


def test_the_ray_keys_reach_the_ray_system_config(hydra_context):
    built = settings("system=ray_local", "system.max_policy_lag=2", "system.num_cpus=3")
    assert built.ray == RaySystemConfig(max_policy_lag=2, num_cpus=3)
    assert built.system == SystemConfig(runner="ray")
    assert settings("system.max_policy_lag=2").ray is None  # the local runner has no Ray


# -- errors ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        (
            ["opponent=league", "opponent.psi=-1"],
            r"^opponent\.psi: LeagueConfig\.psi must be a finite number >= 0, got -1\.0$",
        ),
        (["opponent=polyak", "opponent.alpha=0"], r"^opponent\.alpha: .*in \(0, 1\], got 0\.0"),
        (["opponent=polyak", "opponent.alpha=1.5"], r"^opponent\.alpha: .*in \(0, 1\], got 1\.5"),
        (["opponent=fixed", "opponent.team=messi"], r"^opponent\.team: .*\['chaser', 'naive'"),
        (["env.team_sizes=[0,0]"], r"^env\.team_sizes: .* = 0 is outside 1\.\.11"),
        (["env.team_sizes=[2,12]"], r"^env\.team_sizes: .* = 12 is outside 1\.\.11"),
        (["env.spawn=everywhere"], r"^env\.spawn: spawn must be 'formation' or 'random'"),
        (["network.encoder=cnn"], r"^network\.encoder: .*\('attention', 'feedforward'\)"),
        (["network.embed_size=30"], r"^network\.embed_size, network\.num_heads: "),
        (["ppo.clip=0"], r"^ppo\.clip: PPOConfig\.clip must be > 0"),
        (["curriculum.threshold=2"], r"^curriculum\.threshold: .*\[0, 1\]"),
        (
            ["rollout.fragment_length=30"],
            r"^rollout\.fragment_length, rollout\.chunk_length: .* must be a multiple of",
        ),
        (["rollout.num_workers=0"], r"^rollout\.num_workers: .*positive int"),
        (["system.runner=slurm"], r"^system\.runner: .*\('local', 'ray'\)"),
        (["logger.mode=loud"], r"^logger\.mode: .*\('offline', 'online', 'disabled'\)"),
        (["iterations=0"], r"^iterations must be a positive integer"),
        (["resume=/nonexistent/run"], r"^resume: no checkpoint file or folder"),
        (
            ["run.eval_opponents=[naive,messi]"],
            r"^run\.eval_opponents: team 'messi': 'messi' is not one of the handcrafted teams",
        ),
        (
            ["run.eval_opponents=[naive,naive]"],
            r"^run\.eval_opponents: team label 'naive' appears twice",
        ),
        (
            ["run.eval_opponents=[naive,rcss_naive]"],
            r"^run\.eval_opponents: team 'rcss_naive': ",
        ),
        (["+foo=1"], r"^foo: unknown config key; the top level has the keys \['name', 'seed'"),
        (["+ppo.clipp=0.2"], r"^ppo\.clipp: unknown config key; ppo has the keys \['clip'"),
        (["+env.players=3"], r"^env\.players: unknown config key"),
    ],
)
def test_bad_values_fail_naming_the_key_and_the_allowed_values(hydra_context, overrides, match):
    with pytest.raises(ConfigError, match=match):
        settings(*overrides)


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        (["ppo.clipp=0.2"], r"Could not override 'ppo\.clipp'"),
        (["ppo.lr=fast"], r"Error merging override ppo\.lr=fast"),
        (["env.team_sizes=[one,two]"], r"Error merging override env\.team_sizes"),
        (["seed=zero"], r"Error merging override seed=zero"),
    ],
)
def test_unknown_keys_and_wrong_types_fail_while_composing(hydra_context, overrides, match):
    with pytest.raises(ConfigCompositionException, match=match):
        composed(*overrides)


@pytest.mark.parametrize("override", ["opponent=foo", "env=3v3", "experiment=nope"])
def test_an_unknown_group_option_lists_the_available_ones(hydra_context, override):
    group = override.split("=")[0]
    with pytest.raises(MissingConfigException) as info:
        composed(override)
    message = str(info.value)
    assert f"Available options in '{group}'" in message
    assert all(option in message for option in options(group))


def cli(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    cwd = tmp_path / "cwd"
    cwd.mkdir(exist_ok=True)
    return subprocess.run(
        [sys.executable, "-m", "mappo.train", *args, f"hydra.run.dir={tmp_path / 'run'}"],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "WANDB_MODE": "offline", "WANDB_SILENT": "true"},
    )


def test_the_command_line_prints_a_config_error_in_one_line(tmp_path):
    done = cli(tmp_path, "opponent=league", "opponent.psi=-1")
    assert done.returncode != 0
    assert done.stderr.strip().splitlines() == [
        "config error: opponent.psi: LeagueConfig.psi must be a finite number >= 0, got -1.0"
    ]
    assert "Traceback" not in done.stdout + done.stderr
    assert list((tmp_path / "cwd").iterdir()) == []


def test_rcss_env_options_put_the_games_on_the_server(hydra_context, fake_server):
    for option, size in (("rcss_2v2", 2), ("rcss_11v11", 11)):
        built = settings(f"env={option}", f"simulator.binary={fake_server}")
        assert built.spec.env.team_sizes == (size, size)
        assert built.spec.simulator.name == "rcss"
        assert built.spec.simulator.set_pieces == "auto"
    assert settings().spec.simulator.name == "football_env"
    with pytest.raises(ConfigError, match=r"simulator\.name: .*got 'mujoco'"):
        settings("simulator.name=mujoco")
    with pytest.raises(ConfigError, match=r"simulator.*set_pieces"):
        settings("env=rcss_2v2", "simulator.set_pieces=sometimes")


def test_a_missing_server_is_one_config_error_line(tmp_path):
    done = cli(tmp_path, "env=rcss_2v2", "simulator.binary=/nowhere/rcssserver")
    assert done.returncode != 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(
        "config error: simulator.binary: no rcssserver at '/nowhere/rcssserver'; the rcss "
        "simulator needs rcssserver 19"
    )
    assert list((tmp_path / "cwd").iterdir()) == []


def test_a_server_without_its_libraries_is_one_config_error_line(tmp_path):
    server = tmp_path / "rcssserver"
    server.write_text(
        '#!/bin/sh\necho "$0: error while loading shared libraries: librcssrcg.so.18: cannot '
        'open shared object file: No such file or directory" >&2\nexit 127\n'
    )
    server.chmod(0o755)
    done = cli(tmp_path, "env=rcss_2v2", f"simulator.binary={server}")
    assert done.returncode != 0
    assert done.stderr.strip().splitlines() == [
        f"config error: simulator.binary: {server} cannot load its shared library "
        "librcssrcg.so.18: add the folder that holds it (the install prefix's lib/) to "
        "LD_LIBRARY_PATH"
    ]


def test_the_init_evaluation_opponent_is_the_init_from_team(hydra_context, tmp_path):
    start = tmp_path / "run"
    start.mkdir()
    entries = "run.eval_opponents=[naive,init,origin:init]"
    built = settings(entries, f"init_from={start}")
    assert built.spec.run.eval_opponents == ("naive", f"init={start}", f"origin={start}")
    # a run from scratch leaves it out, so a preset can name it and still run without one
    assert settings(entries).spec.run.eval_opponents == ("naive",)


def test_hybrid_actions_size_the_head_and_leave_out_the_bots(hydra_context, fake_server):
    server = ("env=rcss_2v2", f"simulator.binary={fake_server}", "simulator.action_mode=hybrid")
    built = settings(*server, "opponent=polyak", "run.eval_opponents=[rcss_naive]")
    assert built.spec.network.action_size == 11
    assert built.spec.simulator.action_size == 11
    assert settings("env=rcss_2v2", f"simulator.binary={fake_server}").spec.network.action_size == 2
    # the default evaluation opponents follow the action mode: the server's own teams
    assert settings(*server, "opponent=polyak").spec.run.eval_opponents == ("rcss_naive",)
    with pytest.raises(ConfigError, match=r"^run\.eval_opponents: team 'random': 'random' plays"):
        settings(*server, "opponent=polyak", "run.eval_opponents=[random]")
    with pytest.raises(ConfigError, match=r"^opponent\.handcrafted: \['random', 'naive', 'team"):
        settings(*server, "opponent=league_laptop", "run.eval_opponents=[rcss_naive]")
    with pytest.raises(ConfigError, match=r"^opponent\.team: 'random' plays \[move, rotate\]"):
        settings(*server, "opponent=fixed", "run.eval_opponents=[rcss_naive]")
    with pytest.raises(
        ConfigError, match=r"^simulator\.name, simulator\.action_mode: .*'hybrid' is the"
    ):
        settings("simulator.action_mode=hybrid")
    with pytest.raises(ConfigError, match=r"^network\.action_size: unknown config key"):
        settings("+network.action_size=11")


EXAMPLE_TEAM = Path(__file__).resolve().parents[2] / "examples" / "rcss_naive_team" / "start.sh"


def test_a_server_team_as_the_fixed_opponent(hydra_context, fake_server, monkeypatch):
    with pytest.raises(ConfigError, match=r"RoboCup server only: set simulator\.name=rcss"):
        settings("opponent=fixed", "opponent.team=rcss_naive")
    with pytest.raises(ConfigError, match=r"opponent\.team: external team: no start script"):
        settings("opponent=fixed", "opponent.team=ext:/nonexistent/start.sh")
    server = ["env=rcss_2v2", f"simulator.binary={fake_server}", "opponent=fixed"]
    hybrid = ["simulator.action_mode=hybrid", "run.eval_opponents=[rcss_naive]"]
    built = settings(*server, "opponent.team=rcss_naive", *hybrid)
    assert built.spec.opponent == FixedConfig(team="rcss_naive")  # any action mode: it plays
    monkeypatch.chdir(EXAMPLE_TEAM.parents[2])  # a relative path, from where the run starts
    built = settings(*server, "opponent.team=ext:examples/rcss_naive_team/start.sh")
    assert built.spec.opponent == FixedConfig(team=f"ext={EXAMPLE_TEAM}")


def restated_defaults(values: dict, node: type, where: str) -> list[str]:
    """The keys of `values` (nested sections too) equal to their default in schema `node`."""
    found = []
    for f in dataclasses.fields(node):
        if f.name not in values or f.name == "name":
            continue
        value = values[f.name]
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        if dataclasses.is_dataclass(default) and isinstance(value, dict):
            found += restated_defaults(value, type(default), f"{where}{f.name}.")
        elif value == (list(default) if isinstance(default, tuple) else default):
            found.append(f"{where}{f.name}")
    return found


def opponent_name(path: Path) -> str:
    """The `name` an opponent option sets, or the option it extends sets."""
    import yaml

    values = yaml.safe_load(path.read_text())
    if "name" in values:
        return values["name"]
    (base,) = [d for d in values["defaults"] if d != "_self_" and not d.startswith("/")]
    return opponent_name(path.parent / f"{base.split('@')[0]}.yaml")


def test_no_config_file_restates_a_default_of_its_schema():
    """The dataclasses hold the defaults once: a group option and the primary configs set
    only what differs (the experiment presets may restate one to undo a group's value)."""
    import yaml

    from mappo.evaluate import EvaluateSchema

    conf = Path(CONFIG_DIR)
    files = {conf / "config.yaml": schema.TrainSchema, conf / "evaluate.yaml": EvaluateSchema}
    groups = {
        "env": schema.EnvSchema,
        "network": schema.NetworkSchema,
        "system": schema.SystemSchema,
        "logger": schema.LoggerSchema,
    }
    restated = []
    for path, node in files.items():
        restated += restated_defaults(yaml.safe_load(path.read_text()), node, f"{path.name}: ")
    sections = {**groups, "simulator": schema.SimulatorSchema, "rollout": schema.RolloutSchema}
    for group in (*groups, "opponent"):
        for path in sorted((conf / group).glob("*.yaml")):
            values = yaml.safe_load(path.read_text())
            where = f"{group}/{path.name}: "
            if path.read_text().startswith("# @package _global_"):  # sections of the top level
                for key, section in values.items():
                    if key != "defaults":
                        restated += restated_defaults(section, sections[key], f"{where}{key}.")
                continue
            node = groups.get(group) or schema.OPPONENT_SCHEMAS[opponent_name(path)]
            restated += restated_defaults(values, node, where)
    assert restated == []
