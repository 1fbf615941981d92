"""Teams the RoboCup server env plays itself (`rcss_naive`, external teams `ext=PATH`) as
tournament entries and fixed training opponents, on stand-in server games
(`tests/support/rcss_stand_in.py`); the live games are in tests/rcss_bridge/test_external_live.py.
Also the rollout worker parking its env between fragments."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from rcss_stand_in import StandInGame

from football_env.params import EnvParams
from league import FixedConfig
from league.core import OpponentChoice, OpponentKind, handcrafted_id
from mappo.algorithm.players import ScriptedPlayer
from mappo.algorithm.rollout import RolloutWorker, scripted_opponent
from mappo.config.learning import NetworkConfig
from mappo.config.simulator import SimulatorConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig
from mappo.evaluation.contestants import TeamError, check_source, eval_opponents, parse_team
from mappo.networks.policy import Policy
from rcss_bridge.env import vector
from rcss_bridge.env.config import rcss_script

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rcss_naive_team" / "start.sh"
RCSS = SimulatorConfig(name="rcss")
NET = NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8)
PARAMS = EnvParams.for_team_size(2).replace(episode_length=20)


def test_external_team_entries(tmp_path, monkeypatch):
    monkeypatch.chdir(EXAMPLE.parents[2])
    relative = "examples/rcss_naive_team/start.sh"
    for text in (f"helios:ext={relative}", f"helios=ext:{relative}", f"helios:ext:{relative}"):
        assert parse_team(text).label == "helios"
        assert parse_team(text).source == f"ext={EXAMPLE}"  # absolute: workers start elsewhere
    unlabelled = parse_team(f"ext={relative}")
    assert (unlabelled.label, unlabelled.source) == (f"ext={relative}", f"ext={EXAMPLE}")
    assert unlabelled.is_bot
    assert rcss_script(unlabelled.source) == f"ext={EXAMPLE}"
    assert eval_opponents([f"helios:ext={relative}"], RCSS)[0].source == f"ext={EXAMPLE}"
    with pytest.raises(TeamError, match="RoboCup server only"):
        eval_opponents([f"helios:ext={relative}"])
    with pytest.raises(TeamError, match=r"team 'h': external team: no start script at") as caught:
        check_source(parse_team(f"h:ext={tmp_path}/start.sh"))
    assert "\n" not in str(caught.value)


def test_a_fixed_server_opponent_is_checked_and_made_absolute(tmp_path, monkeypatch):
    monkeypatch.chdir(EXAMPLE.parent)
    assert FixedConfig(team="ext:start.sh").team == f"ext={EXAMPLE}"
    assert FixedConfig(team="rcss_naive").team == "rcss_naive"
    plain = tmp_path / "start.sh"
    plain.write_text("#!/bin/sh\n")
    with pytest.raises(ValueError, match="not executable"):
        FixedConfig(team=f"ext={plain}")
    with pytest.raises(ValueError, match=r"\['rcss_naive'\] or ext=/path/to/start.sh"):
        FixedConfig(team="helios")


def worker(spec: ExperimentSpec) -> RolloutWorker:
    w = RolloutWorker(spec, index=0)
    w.set_weights(Policy(spec.network).state_dict(), version=0)
    return w


def test_a_worker_plays_its_server_opponent_and_parks_between_fragments(monkeypatch):
    monkeypatch.setattr(vector, "RcssGame", StandInGame)
    monkeypatch.setattr(StandInGame, "events", [])
    rollout = RolloutConfig(games_per_worker=2, fragment_length=20, chunk_length=10)
    opponent = FixedConfig("rcss_naive")
    spec = ExperimentSpec(
        env=PARAMS, network=NET, opponent=opponent, rollout=rollout, simulator=RCSS
    )
    assert scripted_opponent(spec) == "naive"
    w = worker(spec)  # its games are built with the server's naive team on the away side
    choice = OpponentChoice(
        opponent_id=handcrafted_id("rcss_naive"),
        kind=OpponentKind.HANDCRAFTED,
        team_name="rcss_naive",
    )
    w.set_opponent(choice)
    (trajectory,), _ = w.collect()
    assert isinstance(w._sides[1].player, ScriptedPlayer)  # fills the side the env plays
    assert trajectory.rewards.shape[0] == 20
    games = {id(game) for game in w.env.games}
    time.sleep(0.5)  # the learner's turn: the keep-alive thread answers every game's cycles
    ours = [(kind, g) for kind, g in StandInGame.events if g in games]  # other tests' envs,
    # never closed, keep theirs alive too
    events = [(kind, g) for kind, g in ours if kind != "keep_alive"]
    alive = {g for kind, g in ours if kind == "keep_alive"}
    # every game parked after the fragment's last step, and kept alive meanwhile ...
    assert [kind for kind, _ in events[-2:]] == ["park", "park"]
    assert {g for _, g in events[-2:]} == games
    assert alive == games
    StandInGame.events.clear()
    w.collect()
    # ... and unparked before the next fragment's first commands
    events = [kind for kind, g in StandInGame.events if kind != "keep_alive" and g in games]
    assert events[:3] == ["unpark", "unpark", "send"]
    w.close()

    other = OpponentChoice(
        opponent_id=handcrafted_id(f"ext={EXAMPLE}"),
        kind=OpponentKind.HANDCRAFTED,
        team_name=f"ext={EXAMPLE}",
    )
    w = worker(spec)
    with pytest.raises(ValueError, match="this worker's games were built for 'naive'"):
        w._apply_opponent(other, None)
    w.close()
