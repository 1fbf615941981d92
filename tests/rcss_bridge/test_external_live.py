"""External RoboCup teams on a real rcssserver 19, through the path a helios-base or Cyrus2D
team takes: the example start script (examples/rcss_naive_team/start.sh) launches the rcss
naive team as one process per player. Skipped when rcssserver is not on PATH."""

from __future__ import annotations

import os
import shutil
import stat
import sys
from pathlib import Path

import numpy as np
import pytest

from football_env.params import EnvParams
from league import FixedConfig
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.simulator import SimulatorConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.evaluation.contestants import TeamError, eval_opponents, parse_team
from mappo.evaluation.games import evaluate
from mappo.logs import metrics as M
from mappo.loop.local import LocalRunner
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.game import RcssGame
from rcss_bridge.env.vector import RCSSVectorEnv
from rcss_bridge.server.external import RcssExternalTeamError, _group_alive

pytestmark = pytest.mark.skipif(
    shutil.which("rcssserver") is None, reason="rcssserver 19 is not on PATH"
)

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rcss_naive_team" / "start.sh"
EXT = f"ext={EXAMPLE}"
RCSS = SimulatorConfig(name="rcss")


@pytest.fixture(autouse=True)
def this_python(monkeypatch):
    """The example's players run on this interpreter (it has the project installed)."""
    monkeypatch.setenv("PYTHON", sys.executable)


def game(scripted, length: int = 100) -> RcssGame:
    params = EnvParams.for_team_size(2, episode_length=length)
    return RcssGame(RcssEnvConfig(params=params, action_mode="simple", scripted=scripted))


@pytest.mark.parametrize("side", [0, 1])
def test_an_external_team_plays_either_side_and_is_stopped(side):
    scripted = (EXT, None) if side == 0 else (None, EXT)
    g = game(scripted)
    rng = np.random.default_rng(side)
    try:
        g.reset(rng)
        assert g.guest is not None
        assert g.guest.running()
        theirs = g.members[side]
        start = g.truth.pos[theirs].copy()
        out = None
        for _ in range(60):  # our players stand still; theirs chase the ball
            out = g.step(np.zeros((4, 2)), rng)
            assert out.failed is None
        moved = np.linalg.norm(g.truth.pos[theirs] - start, axis=1)
        assert (moved > 3.0).all(), moved
        assert (g.players.played[theirs] == 0).all()  # their commands are not ours to see
        pgid = g.guest.pgid
    finally:
        g.close()
    assert pgid is not None
    assert not _group_alive(pgid)


def test_players_that_never_connect_are_one_line_error(tmp_path):
    script = tmp_path / "start.sh"
    script.write_text("#!/bin/sh\necho 'sample_player: no such formation file'\n")
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    params = EnvParams.for_team_size(2, episode_length=50)
    config = RcssEnvConfig(params=params, scripted=(None, f"ext={script}"), connect_timeout_s=3)
    g = RcssGame(config)
    try:
        with pytest.raises(RcssExternalTeamError) as caught:
            g.reset(np.random.default_rng(0))
    finally:
        g.close()
    message = str(caught.value)
    assert "0 of 2 players connected in 3 s" in message
    assert "no such formation file" in message
    assert "\n" not in message


def test_a_restarted_server_gets_a_fresh_team():
    env = RCSSVectorEnv(1, config=RcssEnvConfig(
        params=EnvParams.for_team_size(2, episode_length=200), action_mode="simple",
        scripted=(None, EXT)))  # fmt: skip
    try:
        env.reset(seed=0)
        g = env.games[0]
        first = g.guest.pgid
        g.server._process.kill()  # the server dies mid-game
        zeros = np.zeros((1, 2, 2))
        out = env.step(zeros, zeros)
        for _ in range(5):
            if out.truncated[0]:
                break
            out = env.step(zeros, zeros)
        assert out.truncated[0]
        assert env.failures == 1
        assert first is not None
        assert not _group_alive(first)
        assert g.guest.running()
        assert g.guest.pgid != first
        for _ in range(20):
            out = env.step(zeros, zeros)
        assert env.failures == 1
    finally:
        env.close()


def test_a_tournament_entry_plays_the_external_team():
    spec = parse_team(f"naive_ext:{EXT}")
    assert (spec.label, spec.source) == ("naive_ext", EXT)
    with pytest.raises(TeamError, match="RoboCup server only"):
        eval_opponents([f"naive_ext:{EXT}"])  # football_env has no such team
    params = EnvParams.for_team_size(2, episode_length=100)
    result = evaluate("rcss_naive", EXT, games=2, params=params, seed=0, simulator=RCSS)
    assert result.games == 2
    assert result.voided == 0


def test_training_against_an_external_team():
    spec = ExperimentSpec(
        env=EnvParams.for_team_size(1).replace(episode_length=30),
        network=NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8),
        ppo=PPOConfig(epochs=1),
        opponent=FixedConfig(team=EXT),
        rollout=RolloutConfig(games_per_worker=1, fragment_length=30, chunk_length=15),
        run=RunConfig(eval_every=0, checkpoint_every=0),
        simulator=RCSS,
    )
    with LocalRunner(spec, device="cpu") as runner:
        history = runner.run(iterations=2)
    assert [m[M.ITERATION] for m in history] == [1.0, 2.0]
    assert runner.league.games_played() == {f"bot_{EXT}": 2}


REAL_TEAM = os.environ.get("RCSS_EXTERNAL_TEAM")  # a base team's start.sh, e.g. helios-base's


@pytest.mark.skipif(REAL_TEAM is None, reason="RCSS_EXTERNAL_TEAM names no team's start.sh")
@pytest.mark.parametrize("team_size", [2, 11])
def test_a_real_base_team_plays_and_leaves_nothing_behind(team_size):
    """A team someone built (helios-base, Cyrus2D) through the same path: every game counted,
    none voided, and no process of the team left afterwards."""
    params = EnvParams.for_team_size(team_size, episode_length=200)
    result = evaluate("rcss_naive", f"ext={REAL_TEAM}", games=2, params=params, simulator=RCSS)
    assert result.games == 2
    assert result.voided == 0
    assert _running_in(Path(REAL_TEAM).resolve().parent) == []


def _running_in(folder: Path) -> list[int]:
    """Live processes (not zombies) whose working directory is `folder`: the script and
    every player it started run there."""
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            state = (proc / "stat").read_text().rsplit(")", 1)[1].split()[0]
            cwd = (proc / "cwd").resolve()
        except (OSError, IndexError):
            continue
        if state != "Z" and cwd == folder:
            found.append(int(proc.name))
    return found
