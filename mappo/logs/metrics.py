"""Metric names, each defined once, by namespace: `losses/*`, `train/*`, `env/*`,
`eval/<team>/*`, `league/*` (the league's own names live in `league.core`)."""

from __future__ import annotations

from typing import Final

# losses/*: one PPO update.
POLICY_LOSS: Final = "losses/policy"
VALUE_LOSS: Final = "losses/value"
ENTROPY: Final = "losses/entropy"
APPROX_KL: Final = "losses/approx_kl"
CLIP_FRACTION: Final = "losses/clip_fraction"
GRAD_NORM_POLICY: Final = "losses/grad_norm_policy"
GRAD_NORM_CRITIC: Final = "losses/grad_norm_critic"
EXPLAINED_VARIANCE: Final = "losses/explained_variance"
ACTION_STD: Final = "losses/action_std"

# train/*: throughput and bookkeeping.
ITERATION: Final = "train/iteration"
AGENT_STEPS: Final = "train/agent_steps"
AGENT_STEPS_PER_S: Final = "train/agent_steps_per_s"
LEARN_AGENT_STEPS_PER_S: Final = "train/learn_agent_steps_per_s"
EPISODES: Final = "train/episodes"
LEARNING_RATE: Final = "train/lr"  # the update's step size (PPOConfig.lr_schedule)
POLICY_LAG: Final = "train/policy_lag"
POLICY_LAG_MAX: Final = "train/policy_lag_max"  # largest lag in the update's batch
DROPPED_FRAGMENTS: Final = "train/dropped_fragments"  # stale or surplus fragments dropped
WORKER_RESTARTS: Final = "train/worker_restarts"  # dead rollout workers replaced so far
LOST_FRAGMENTS: Final = "train/lost_fragments"  # fragments lost with their node so far
# rollout workers whose current actor has delivered a fragment (a replacement counts once
# its first fragment is in): the system's worker count after a lost node
WORKERS_DELIVERING: Final = "train/workers_delivering"
LEARNER_BUSY: Final = "train/learner_busy_fraction"
UPDATE_SECONDS: Final = "train/update_seconds"
WORKER_SECONDS: Final = "train/worker_fragment_seconds"
WORKER_AGENT_STEPS_PER_S: Final = "train/worker_agent_steps_per_s"
WORKER_GAMES: Final = "train/worker_games"
# Ray only: the update's fragments in bytes per agent-step (`Trajectory.nbytes`), and the
# cluster's object store after the update (in shared memory now; spilled to disk so far)
FRAGMENT_BYTES_PER_STEP: Final = "train/fragment_bytes_per_agent_step"
OBJECT_STORE_MIB: Final = "train/object_store_mib"
OBJECT_STORE_OBJECTS: Final = "train/object_store_objects"
OBJECT_STORE_SPILLED_MIB: Final = "train/object_store_spilled_mib"

# env/*: what the games look like.
ENV_GOALS_FOR: Final = "env/goals_for_per_game"
ENV_GOALS_AGAINST: Final = "env/goals_against_per_game"
ENV_SCORING_RATE: Final = "env/scoring_game_fraction"
ENV_SHAPING: Final = "env/shaping_on"
# on the RoboCup server, per fragment: episodes a server fault cut short (truncated, not
# ended) and cycles the servers ran without some player's commands (a stalled worker)
ENV_SERVER_FAULTS: Final = "env/server_faults"
ENV_MISSED_CYCLES: Final = "env/missed_cycles"
ENV_RETURN: Final = "env/mean_step_reward"


# eval/*: an evaluation names the update whose policy it measured (a Ray run's evaluations
# finish some updates later, and are logged in the row of the update they finished in)
EVAL_ITERATION: Final = "eval/iteration"
EVAL_SECONDS: Final = "eval/seconds"  # the run's clock when that update was made


def eval_metric(team: str, stat: str) -> str:
    """`eval/<team>/<stat>`, stat one of score, win, draw, loss, goals_for, goals_against."""
    return f"eval/{team}/{stat}"
