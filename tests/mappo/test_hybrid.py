"""The hybrid action head (issue 11): with `simulator.action_mode=hybrid` the policy's head has
the server's 11 action values (the paper's Table 1), and training, checkpoints and
evaluation carry that size through; teams that cannot play such games fail with one message.
The games here are stand-ins for server games (`tests/support/rcss_stand_in.py`); the same run on a
live rcssserver is in `test_rcss_training.py`."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from rcss_stand_in import StandInGame

from football_env.observation import OBS_KEYS, obs_shapes
from football_env.params import HOME, EnvParams
from league import SelfPlayConfig
from mappo.algorithm.players import make_player
from mappo.algorithm.rollout import RolloutWorker
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.simulator import SimulatorConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.evaluation.contestants import Contestant, TeamError, check_contestant
from mappo.logs import metrics as M
from mappo.loop.checkpoint import load_policy, save_checkpoint, with_config
from mappo.loop.local import LocalRunner
from mappo.networks.policy import Policy
from rcss_bridge.contract.actions import HYBRID_SIZE
from rcss_bridge.env import vector

HYBRID = SimulatorConfig(name="rcss", action_mode="hybrid")
NET = NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16)
PARAMS = EnvParams.for_team_size(2).replace(episode_length=50)


def observations(m: int, params: EnvParams = PARAMS) -> dict[str, torch.Tensor]:
    shapes = obs_shapes(params, HOME)
    return {key: torch.rand((m, *shapes[key])) for key in OBS_KEYS}


def test_the_head_has_the_simulators_action_size() -> None:
    assert HYBRID.action_size == HYBRID_SIZE == 11
    assert SimulatorConfig().action_size == 2
    policy = Policy(dataclasses.replace(NET, action_size=HYBRID.action_size))
    action, log_prob, _ = policy.act(observations(6), policy.initial_state(6))
    assert action.shape == (6, 11)
    assert log_prob.shape == (6,)
    assert (action.abs() <= 1.0).all()
    # log π of the actions it took, as the learner recomputes them along a sequence
    steps = {key: value[None] for key, value in observations(6).items()}
    log_probs, entropy = policy.evaluate_actions(
        steps, action[None], policy.initial_state(6), torch.zeros(1, 6)
    )
    assert log_probs.shape == (1, 6)
    assert torch.isfinite(log_probs).all()
    assert torch.isfinite(entropy).all()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"action_mode": "paper"}, r"action_mode must be one of \('simple', 'hybrid'\)"),
        ({"action_mode": "hybrid"}, r"'hybrid' is the RoboCup server's"),
    ],
)
def test_the_action_mode_is_checked(kwargs: dict[str, str], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SimulatorConfig(**kwargs)


def test_a_spec_whose_head_is_not_the_simulators_fails() -> None:
    with pytest.raises(ValueError, match=r"network\.action_size 2 differs from the 11 values"):
        ExperimentSpec(env=PARAMS, network=NET, simulator=HYBRID)


def test_teams_that_cannot_play_hybrid_games_are_named() -> None:
    simple_policy = Policy(NET)
    hybrid_policy = Policy(dataclasses.replace(NET, action_size=11))
    with pytest.raises(ValueError, match=r"'naive' plays \[move, rotate\] actions"):
        make_player("naive", params=PARAMS, team=1, num_games=2, on_server=True, action_size=11)
    with pytest.raises(ValueError, match="a policy of 2 action values cannot play games of 11"):
        make_player(simple_policy, params=PARAMS, team=0, num_games=2, action_size=11)
    with pytest.raises(TeamError, match="team 'mine': a policy of 11 action values"):
        check_contestant(Contestant("mine", hybrid_policy), SimulatorConfig())  # football_env
    check_contestant(Contestant("mine", hybrid_policy), HYBRID)
    check_contestant(Contestant("server", "rcss_naive"), HYBRID)
    scripted = make_player(
        "rcss_naive", params=PARAMS, team=1, num_games=2, on_server=True, action_size=11
    )
    assert scripted.act({}, np.ones(2, bool)).shape == (2, 2, 11)


def test_a_hybrid_run_trains_checkpoints_and_restores_its_head(monkeypatch, tmp_path) -> None:
    """Two updates on stand-in server games in hybrid mode: the games get 11 values a player,
    the learner learns from them, and the checkpoint's policy comes back with that head."""
    monkeypatch.setattr(vector, "RcssGame", StandInGame)
    monkeypatch.setattr(StandInGame, "received", [])
    network = dataclasses.replace(NET, action_size=11)
    spec = ExperimentSpec(
        env=PARAMS,
        network=network,
        ppo=PPOConfig(epochs=1),
        opponent=SelfPlayConfig(),
        rollout=RolloutConfig(games_per_worker=2, fragment_length=50, chunk_length=25),
        run=RunConfig(eval_every=0, checkpoint_every=0, eval_opponents=()),
        simulator=HYBRID,
    )
    runner = LocalRunner(spec, device="cpu")
    history = runner.run(iterations=2)
    assert [h[M.ITERATION] for h in history] == [1.0, 2.0]
    assert all(np.isfinite(h[M.POLICY_LOSS]) for h in history)
    assert set(StandInGame.received) == {(4, 11)}  # 2 + 2 players, 11 values each
    assert len(StandInGame.received) == 2 * 2 * 50  # 2 games, 2 updates of 50 steps
    # the stand-in's server misses a cycle at each episode's third step: one per game and
    # 50-step episode; no server died
    assert [h[M.ENV_MISSED_CYCLES] for h in history] == [2.0, 2.0]
    assert [h[M.ENV_SERVER_FAULTS] for h in history] == [0.0, 0.0]

    config = {"network": {k: v for k, v in dataclasses.asdict(NET).items() if k != "action_size"}}
    state = with_config({"learner": runner.learner.state_dict()}, config)
    restored = load_policy(save_checkpoint(tmp_path, 2, state))
    assert restored.network.action_size == 11
    trained = runner.learner.weights()
    for name, value in restored.policy.state_dict().items():
        torch.testing.assert_close(value, trained[name].cpu())


def test_a_worker_on_the_server_reports_its_fragments_faults_and_missed_cycles(monkeypatch):
    """Stand-in servers that die at every episode's fifth step and miss its third cycle:
    50 steps of 2 games are 10 episodes each, every one cut short and missing a cycle."""
    monkeypatch.setattr(vector, "RcssGame", StandInGame)
    monkeypatch.setattr(StandInGame, "fail_at", 5)
    network = dataclasses.replace(NET, action_size=HYBRID_SIZE)
    rollout = RolloutConfig(games_per_worker=2, fragment_length=50, chunk_length=25)
    spec = ExperimentSpec(env=PARAMS, network=network, rollout=rollout, simulator=HYBRID)
    worker = RolloutWorker(spec, index=0)
    worker.set_weights(Policy(network).state_dict(), version=0)
    (trajectory,), metrics = worker.collect()
    assert metrics[M.ENV_SERVER_FAULTS] == 20.0
    assert metrics[M.ENV_MISSED_CYCLES] == 20.0
    assert trajectory.truncated.sum() == 20
    _, metrics = worker.collect()  # counts per fragment, not so far
    assert metrics[M.ENV_SERVER_FAULTS] == 20.0
