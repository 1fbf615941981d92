"""Learning must be real: 1v1 against `random`, with shaping, measurably improves.

Calibration (this machine, 2 cores shared with other work): with the settings below the
untrained policy scores about 0.5 against random over 200 games (both sides rarely score);
after 20 updates (about 40 s) it scores 0.85, after 30 about 0.99. The test trains for 30
updates and asks for at least 0.8 and at least 0.25 above the untrained policy: a margin of
several standard errors (s.e. of a 200-game score is at most 0.035).
"""

from __future__ import annotations

import torch

from football_env import EnvParams
from league import FixedConfig
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.evaluation.games import evaluate
from mappo.loop.local import LocalRunner

SMALL = NetworkConfig(hidden_size=64, embed_size=32, num_heads=2, lstm_size=64)
FAST = PPOConfig(lr=1e-3, num_minibatches=8, entropy_coef=0.0)


def test_one_v_one_learns_to_beat_random():
    torch.set_num_threads(1)
    spec = ExperimentSpec(
        env=EnvParams.for_team_size(1),
        opponent=FixedConfig(team="random"),
        network=SMALL,
        ppo=FAST,
        rollout=RolloutConfig(games_per_worker=32, fragment_length=100),
        run=RunConfig(eval_every=0, checkpoint_every=0),
        seed=0,
    )
    runner = LocalRunner(spec, device="cpu")
    policy = runner.workers[0].policy
    before = evaluate(policy, "random", games=200, team_size=1, seed=123)
    runner.run(iterations=30)
    policy.load_state_dict(runner.learner.weights())
    after = evaluate(policy, "random", games=200, team_size=1, seed=123)
    assert after.score >= 0.8, (before, after)
    assert after.score >= before.score + 0.25, (before, after)
    assert after.goals_for > before.goals_for + 0.5  # it learned to score, not only to defend
