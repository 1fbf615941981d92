"""RCSSParallelEnv and RCSSVectorEnv on a real rcssserver 19 (skipped when it is not on PATH).

Episodes are short and nothing is timed: the machine may be loaded.
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import time

import numpy as np
import pytest
import torch
from pettingzoo.test import parallel_api_test

from football_env.observation import (
    BALL,
    G_BALL,
    G_TEAM,
    OBS_KEYS,
    OPPONENTS_MASK,
    TEAMMATES_MASK,
    obs_shapes,
)
from football_env.parallel_env import GOALS, OUTCOME, SCORE
from football_env.params import AWAY, HOME, EnvParams
from mappo.algorithm.players import make_players
from mappo.evaluation.games import play_episode
from mappo.networks.policy import Policy
from rcss_bridge.contract.actions import BodyCommand, hybrid_action
from rcss_bridge.contract.observe import cone_view
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.parallel import MISSED_CYCLES, SERVER_ERROR, RCSSParallelEnv
from rcss_bridge.env.vector import RCSSVectorEnv
from rcss_bridge.naive import NaivePlayer
from rcss_bridge.perception.localisation import normalize_angle
from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import Hear
from rcss_bridge.server.clients import RcssMissedCycle

pytestmark = pytest.mark.skipif(
    shutil.which("rcssserver") is None, reason="rcssserver 19 is not on PATH"
)


def config(n_home: int, n_away: int, length: int, **kwargs) -> RcssEnvConfig:
    return RcssEnvConfig(
        params=EnvParams(team_sizes=(n_home, n_away), episode_length=length), **kwargs
    )


def test_parallel_api():
    env = RCSSParallelEnv(config(2, 1, 12, action_mode="hybrid", vision="cone"))
    try:
        parallel_api_test(env, num_cycles=20)  # three episodes of 12 cycles on one server
        obs, _ = env.reset(seed=1)
        for agent, view in obs.items():
            assert env.observation_space(agent).contains(view), agent
        assert env.state().shape == (5 + 2 * 10 + 1 * 10,)
    finally:
        env.close()


def test_11v11_episode_with_random_actions_localises():
    # 100 cycles (not 400, for time): every player's pose estimate against the truth, and
    # what the home team's sees show against football_env's cone on the true state
    env = RCSSParallelEnv(config(11, 11, 100, action_mode="simple"))
    try:
        obs, _ = env.reset(seed=0)
        shapes = obs_shapes(env.params, AWAY)
        assert {k: v.shape for k, v in obs["away_10"].items()} == shapes
        game = env.game
        position, heading, ball_error = [], [], []
        seen = in_cone = 0.0
        rng = np.random.default_rng(0)
        steps = 0
        while env.agents:
            actions = {a: rng.uniform([0, -1], [1, 1]).astype(np.float32) for a in env.agents}
            obs, rewards, _, truncations, infos = env.step(actions)
            steps += 1
            assert all(math.isfinite(r) for r in rewards.values())
            truth = game.truth
            assert truth is not None
            for p, localiser in enumerate(game.players.localisers):
                pose = localiser.pose
                assert pose is not None
                position.append(math.dist((pose.x, pose.y), truth.pos[p]))
                heading.append(abs(normalize_angle(pose.body - truth.body[p])))
            home = game.members[HOME]
            ball, _, mask = cone_view(
                truth=truth, own=home, opp=game.members[AWAY], last_action=game.players.last_action,
                scales=game.scales,
            )  # fmt: skip
            view = out_of(obs, "home")
            seen += view[TEAMMATES_MASK].sum() + view[OPPONENTS_MASK].sum()
            in_cone += mask.sum()
            both = (view[BALL][:, 0] > 0) & (ball[:, 0] > 0)
            ego = (view[BALL][both, 1:3] - ball[both, 1:3]) * game.scales.half_length
            ball_error += np.hypot(ego[:, 0], ego[:, 1]).tolist()
        assert steps == 100
        assert all(truncations.values())
        assert OUTCOME in infos["home_0"]
        assert np.median(position) < 0.5
        assert np.percentile(position, 95) < 2.0
        assert np.median(heading) < 3.0
        # the wide view is football_env's 180 degree cone; a see every third cycle, and
        # object distances quantised by about 5%
        assert seen > 0.8 * in_cone
        assert np.median(ball_error) < 1.5
        # both teams see their own canonical frames: home starts in x < 0, away too
        assert env.global_state(HOME)[G_TEAM][:, 6].max() <= 0.0
        assert env.global_state(AWAY)[G_TEAM][:, 6].max() <= 0.0
        obs, _ = env.reset()  # the next episode on the same server
        assert obs["home_0"]["self"][8] == 1.0  # time remaining
    finally:
        env.close()


def out_of(obs: dict, team: str) -> dict[str, np.ndarray]:
    """One team's `[N, ...]` arrays from the per-agent observations."""
    agents = sorted((a for a in obs if a.startswith(team)), key=lambda a: int(a.split("_")[1]))
    return {key: np.stack([obs[a][key] for a in agents]) for key in OBS_KEYS}


def parse(command: str) -> BodyCommand:
    """NaivePlayer's command text as a BodyCommand: `(kick 100.0 30.0)` -> kick 100, 30."""
    if not command:
        return BodyCommand("none")
    name, *values = command.strip("()").split()
    numbers = [float(v) for v in values]
    if name == "turn":
        return BodyCommand("turn", numbers[0])
    return BodyCommand(name, numbers[0], numbers[1] if len(numbers) > 1 else 0.0)  # type: ignore[arg-type]


def test_naive_rcss_team_scores_against_a_standing_team():
    # two rcss naive players (through the hybrid actions) against one that stands still;
    # the ball starts at the centre spot
    cfg = config(2, 1, 800, action_mode="hybrid")
    cfg = RcssEnvConfig(params=cfg.params.replace(ball_spawn="centre"), action_mode="hybrid")
    env = RCSSParallelEnv(cfg)
    try:
        env.reset(seed=0)
        game = env.game
        bots = [NaivePlayer(side="l") for _ in range(2)]
        cycles = 0
        while cycles < 800:
            cycles += 1
            texts = [bot.act(game.players.messages[i]) for i, bot in enumerate(bots)]
            actions = {
                f"home_{i}": hybrid_action(command=parse(text), limits=game.limits)
                for i, text in enumerate(texts)
            }
            actions["away_0"] = hybrid_action(command=BodyCommand("none"), limits=game.limits)
            _, rewards, _, _, infos = env.step(actions)
            if infos["home_0"][GOALS] != (0, 0):
                break
        assert infos["home_0"][GOALS] == (1, 0), f"no goal in {cycles} cycles"
        assert infos["away_0"][SCORE] == (0, 1)
        assert rewards["home_0"] > 0.5
        assert rewards["away_0"] < -0.5
        # the step returns the kick-off: the ball back at the centre spot, play on
        assert env.global_state(HOME)[G_BALL][:2] == pytest.approx([0.0, 0.0], abs=0.01)
    finally:
        env.close()


def test_a_ball_kicked_out_is_put_back_while_shaping():
    # referee_events.txt's kick-in: home 1 at (0, 31) facing the touch line kicks the ball
    # at (0, 31.6) out; the referee calls kick_in_r and the trainer plays on at once
    env = RCSSParallelEnv(config(1, 1, 50, action_mode="hybrid"))
    try:
        env.reset(seed=0)
        game = env.game
        game.add_trainer_commands(
            [commands.move_player("home", 1, 0, 31, 90, 0, 0), commands.move_ball(0, 31.6, 0, 0)]
        )
        idle = hybrid_action(command=BodyCommand("none"), limits=game.limits)
        kick = hybrid_action(command=BodyCommand("kick", 100.0, 0.0), limits=game.limits)
        env.step({"home_0": idle, "away_0": idle})
        heard = []
        for action in [kick] + [idle] * 6:
            env.step({"home_0": action, "away_0": idle})
            heard += [m.message for m in game.players.messages[1] if isinstance(m, Hear)]
        assert "kick_in_r" in heard
        assert heard[-1] == "play_on"  # put back in play by the trainer
        assert game.truth is not None
        assert abs(game.truth.ball_pos[1]) < 34.0
    finally:
        env.close()


def test_simple_rotate_turns_0_4_rad_and_missed_cycles_are_counted():
    env = RCSSParallelEnv(config(1, 1, 50, action_mode="simple"))
    try:
        obs, _ = env.reset(seed=0)
        game = env.game
        spin = {"home_0": np.array([0.0, 1.0]), "away_0": np.zeros(2)}
        directions, headings = [], []
        for _ in range(6):
            obs, *_ = env.step(spin)
            assert game.truth is not None
            directions.append(game.truth.body[0])
            headings.append(math.atan2(obs["home_0"]["self"][3], obs["home_0"]["self"][2]))
        # the server turns clockwise by degrees(0.4) = 22.9 a cycle (its noise is +-10%);
        # the player's own canonical heading (y up) falls by 0.4 rad a cycle
        turns = np.diff(np.unwrap(np.radians(directions)))
        assert np.degrees(turns.mean()) == pytest.approx(22.92, abs=2.0)
        assert np.diff(np.unwrap(headings)).mean() == pytest.approx(-0.4, abs=0.04)
        # a cycle the server ran without some client's commands: its messages are merged
        # and the step goes on, counting it
        receive = game.clients.receive

        def skipped(*args, **kwargs):
            raise RcssMissedCycle(receive(*args, **kwargs), ["home 1"])

        game.clients.receive = skipped  # type: ignore[method-assign]
        _, _, _, truncations, infos = env.step(spin)
        game.clients.receive = receive  # type: ignore[method-assign]
        assert infos["home_0"][MISSED_CYCLES] == 1
        assert not any(truncations.values())
        _, _, _, _, infos = env.step(spin)
        assert infos["home_0"][MISSED_CYCLES] == 0
    finally:
        env.close()


@pytest.mark.parametrize(("kick_aim", "direction"), [("ahead", 90.0), ("goal", -23.96)])
def test_a_simple_kick_goes_ahead_or_at_the_goal(kick_aim, direction):
    # home 1 at (30, 10) facing 90 (server frame: +y), the ball 0.5 in front: ahead it goes
    # along +y; aimed, at the right goal's centre (52.5, 0), atan2(-10, 22.5) = -24 degrees
    params = EnvParams.rcss(1, episode_length=50, kick_aim=kick_aim)
    env = RCSSParallelEnv(RcssEnvConfig(params=params, action_mode="simple"))
    try:
        env.reset(seed=0)
        game = env.game
        game.add_trainer_commands([commands.move_player("home", 1, 30, 10, 90, 0, 0)])
        idle, kick = {"home_0": np.zeros(2), "away_0": np.zeros(2)}, np.array([1.0, 0.0])
        for _ in range(4):  # a see or two: the player's pose estimate settles
            env.step(idle)
        game.add_trainer_commands([commands.move_ball(30, 10.5, 0, 0)])
        env.step(idle)
        env.step({**idle, "home_0": kick})
        env.step(idle)
        assert game.truth is not None
        vx, vy = game.truth.ball_vel
        assert math.hypot(vx, vy) > 1.0  # kicked
        assert normalize_angle(math.degrees(math.atan2(vy, vx)) - direction) == pytest.approx(
            0.0, abs=12.0
        )  # the kick's noise and the pose estimate's error
    finally:
        env.close()


def test_killed_server_truncates_and_the_next_reset_restarts_it():
    env = RCSSParallelEnv(config(1, 1, 50, action_mode="simple"))
    try:
        env.reset(seed=0)
        still = {agent: np.zeros(2, np.float32) for agent in env.agents}
        env.step(still)
        pid = env.game.server.pid
        assert pid is not None
        os.kill(pid, signal.SIGKILL)
        obs, rewards, _, truncations, infos = env.step(still)
        assert all(truncations.values())
        assert "RcssServerDied" in infos["home_0"][SERVER_ERROR]
        assert set(obs) == set(env.possible_agents)
        assert rewards == {"home_0": 0.0, "away_0": 0.0}
        assert env.agents == []
        env.reset()
        assert env.game.server.pid != pid
        assert env.game.restarts == 1
        _, _, _, truncations, _ = env.step(still)
        assert not any(truncations.values())
    finally:
        env.close()


def test_vector_env_plays_a_football_env_policy():
    # a fresh football_env Policy against football_env's naive bot, in mappo's episode loop
    torch.manual_seed(0)
    params = EnvParams.for_team_size(1, episode_length=30, shaping=False)
    with RCSSVectorEnv(2, params, seed=0) as env:
        players = make_players(Policy(), "naive", params=params, num_games=2, seed=0)
        final, void = play_episode(env, players, seed=0)  # type: ignore[arg-type]
        assert not void.any()
        assert final.shape == (2, 2)
        out = env.reset(seed=3)
        for key in OBS_KEYS:
            assert out.obs[HOME][key].shape == (2, 1, *obs_shapes(params, HOME)[key])
        still = np.zeros((2, 1, 2))
        for t in range(1, 31):
            out = env.step(still, still)
            assert out.done.all() == (t == 30)
        assert (out.score == 0).all()  # a new episode runs
        assert out.reward[HOME].shape == (2, 1)
        env.set_shaping(True)
        assert env.params.shaping
        assert env.failures == 0


def test_a_parked_env_outlives_the_servers_patience_and_resumes_where_it_was():
    """rcssserver exits after 20 cycles in a row that waited 1.25 s for a client (25 s): a
    parked env keeps its servers cycling for longer than that, and its next step starts from
    the state it was parked in (the ball rolling at 2 m per cycle had run on meanwhile)."""
    env = RCSSVectorEnv(2, config=config(1, 1, 400, action_mode="simple"))
    zeros = np.zeros((2, 1, 2))
    try:
        env.reset(seed=0)
        for game in env.games:
            game.add_trainer_commands([commands.move_ball(0.0, 0.0, 2.0, 0.0)])
        env.step(zeros, zeros)
        before = [game.truth for game in env.games]
        env.park()
        time.sleep(27.0)  # ~135 cycles: unrestored, the ball would have rolled ~30 m on
        env.step(zeros, zeros)
        assert env.failures == 0
        for game, parked in zip(env.games, before, strict=True):
            # one cycle on from the parked state: pos + vel (the server's noise is ~5 % of vel)
            expected = parked.ball_pos + parked.ball_vel
            np.testing.assert_allclose(game.truth.ball_pos, expected, atol=0.3)
            np.testing.assert_allclose(game.truth.pos, parked.pos + parked.vel, atol=0.3)
    finally:
        env.close()
