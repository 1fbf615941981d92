"""The opponent-scheme interface and the values that cross it.

An opponent scheme picks who the learning team plays, learns from the results, and follows
the learner's weights. The training system drives one scheme (through `LeagueManager`) like
this, with the workers and the learner in any number of processes:

    scheme = make_scheme(LeagueConfig(), seed=0)
    scheme.on_learner_update(learner.weights(), iteration=0)    # the initial policy
    while training:
        # on a rollout worker
        choice = scheme.sample()                                 # OpponentChoice
        if choice.kind is OpponentKind.WEIGHTS:                  # a snapshot or Polyak copy
            opponent = build_policy(scheme.opponent_weights(choice.opponent_id))
        elif choice.kind is OpponentKind.LATEST:                 # self-play
            opponent = worker_policy
        else:                                                    # OpponentKind.HANDCRAFTED
            opponent = make_team(choice.team_name, params, AWAY)
        results = play(opponent)                                 # list[GameResult]
        scheme.record(results)
        # on the learner, after each update
        scheme.on_learner_update(learner.weights(), iteration)
        logger.log(scheme.metrics())
        checkpoint["league"] = scheme.state_dict()

`(choice.opponent_id, choice.version)` names a set of weights for good, so workers can cache
them. Every `GameResult.outcome` is the learning team's (win 1, draw 0.5, loss 0).
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import torch

from league.formulas import OUTCOMES, game_outcome

Weights = dict[str, torch.Tensor]  # a policy state dict (parameter name -> tensor)
StateDict = dict[str, Any]  # tensors, numbers, strings, None, lists and dicts of those

# Opponent ids.
LATEST_ID = "latest"  # the learner's current policy (self-play)
POLYAK_ID = "polyak"  # the Polyak-averaged copy of the policy


def snapshot_id(iteration: int) -> str:
    """The id of the policy snapshot taken at learner `iteration`."""
    return f"snapshot_{iteration}"


HANDCRAFTED_PREFIX = "bot_"


def handcrafted_id(team_name: str) -> str:
    """The id of the handcrafted team `team_name` (a `football_env.teams` name)."""
    return f"{HANDCRAFTED_PREFIX}{team_name}"


def is_handcrafted_id(opponent_id: str) -> bool:
    """Whether `opponent_id` names a handcrafted team (`handcrafted_id`), not a policy."""
    return opponent_id.startswith(HANDCRAFTED_PREFIX)


# Metric names (all under `league/`).
METRIC_SIZE = "league/size"  # how many opponents can be sampled
METRIC_POLYAK_FROZEN = "league/polyak_frozen"  # 1 while the Polyak opponent is frozen
METRIC_POLYAK_LAG = "league/polyak_lag"  # learner iterations since the Polyak weights moved
METRIC_GAMES_TOTAL = "league/games_total"  # games recorded by the manager
_P_PREFIX = "league/p/"  # sampling probability of each opponent
_WIN_RATE_PREFIX = "league/win_rate/"  # each opponent's win rate vs the current policy
_GAMES_PREFIX = "league/games/"  # games recorded against each opponent


def metric_p(opponent_id: str) -> str:
    return _P_PREFIX + opponent_id


def metric_win_rate(opponent_id: str) -> str:
    return _WIN_RATE_PREFIX + opponent_id


def metric_games(opponent_id: str) -> str:
    return _GAMES_PREFIX + opponent_id


class OpponentKind(str, enum.Enum):
    """How a worker builds an opponent."""

    LATEST = "latest"  # run the worker's own, latest policy for both teams
    WEIGHTS = "weights"  # load `opponent_weights(opponent_id)` into a copy of the policy
    HANDCRAFTED = "handcrafted"  # `football_env.teams.make_team(team_name, ...)`


@dataclass(frozen=True)
class OpponentChoice:
    """Who to play and what a worker needs to build it."""

    opponent_id: str  # the key for results, weights and metrics
    kind: OpponentKind
    version: int | None = None  # WEIGHTS only: the learner iteration the weights date from
    team_name: str | None = None  # HANDCRAFTED only: the `football_env.teams` name

    def __post_init__(self) -> None:
        if (self.kind is OpponentKind.WEIGHTS) != (self.version is not None):
            raise ValueError(f"version is set exactly for WEIGHTS opponents: {self}")
        if (self.kind is OpponentKind.HANDCRAFTED) != (self.team_name is not None):
            raise ValueError(f"team_name is set exactly for HANDCRAFTED opponents: {self}")

    def to_state(self) -> StateDict:
        return {
            "opponent_id": self.opponent_id,
            "kind": self.kind.value,
            "version": self.version,
            "team_name": self.team_name,
        }

    @classmethod
    def from_state(cls, state: Mapping[str, Any]) -> OpponentChoice:
        return cls(
            opponent_id=state["opponent_id"],
            kind=OpponentKind(state["kind"]),
            version=state["version"],
            team_name=state["team_name"],
        )


@dataclass(frozen=True)
class GameResult:
    """One finished game, seen from the learning team."""

    opponent_id: str
    outcome: float  # the learning team's: win 1, draw 0.5, loss 0
    goals_for: int  # goals of the learning team
    goals_against: int
    policy_version: int  # the learner iteration of the policy that played it

    def __post_init__(self) -> None:
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, got {self.outcome}")
        object.__setattr__(self, "outcome", float(self.outcome))

    @classmethod
    def from_goals(
        cls, *, opponent_id: str, goals_for: int, goals_against: int, policy_version: int
    ) -> GameResult:
        """The result whose outcome follows from the score."""
        return cls(
            opponent_id=opponent_id,
            outcome=game_outcome(goals_for=goals_for, goals_against=goals_against),
            goals_for=goals_for,
            goals_against=goals_against,
            policy_version=policy_version,
        )


class OpponentScheme(Protocol):
    """Picks opponents, records results, follows the learner; see the module docstring."""

    def sample(self) -> OpponentChoice:
        """Draws the opponent of the next games (with the scheme's own seeded RNG)."""
        ...

    def describe(self, opponent_id: str) -> OpponentChoice:
        """The current choice for `opponent_id` (its current version); `KeyError` if unknown."""
        ...

    def opponent_weights(self, opponent_id: str) -> Weights | None:
        """The weights of a WEIGHTS opponent (read-only, CPU), None for the other kinds."""
        ...

    def record(self, results: Sequence[GameResult]) -> None:
        """Takes in finished games; `ValueError` for an opponent id it never had."""
        ...

    def on_learner_update(self, weights: Weights, iteration: int) -> None:
        """Follows the learner after update `iteration` (0: the initial policy)."""
        ...

    def metrics(self) -> dict[str, float]:
        """Scalars under `league/` (the `METRIC_*` names and `metric_*(id)` keys)."""
        ...

    def state_dict(self) -> StateDict:
        """Everything needed to continue exactly: loadable by `torch.load(weights_only=True)`."""
        ...

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restores a `state_dict()`; the next samples equal those the saved scheme would draw."""
        ...
