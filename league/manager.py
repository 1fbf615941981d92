"""`LeagueManager`, the one object the training system talks to about opponents.

    manager = LeagueManager(make_scheme(LeagueConfig(), seed=cfg.seed))
    manager.on_learner_update(learner.weights(), iteration=0)
    # a rollout worker, caching weights by (id, version)
    choice = manager.sample()
    if choice.kind is OpponentKind.WEIGHTS and cache.version(choice.opponent_id) != choice.version:
        cache.put(manager.fetch_weights(choice.opponent_id))  # carries its own version
    ...
    manager.record(results)                                     # list[GameResult]

The Ray module wraps this class as an actor unchanged; nothing here knows about Ray.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from league.checkpoint import check_keys
from league.config import FixedConfig, LeagueConfig, PolyakConfig, SchemeConfig, SelfPlayConfig
from league.core import (
    METRIC_GAMES_TOTAL,
    GameResult,
    OpponentChoice,
    OpponentScheme,
    StateDict,
    Weights,
    metric_games,
)
from league.fixed import FixedOpponent
from league.polyak import PolyakOpponent
from league.self_play import SelfPlay
from league.snapshots import League

_STATE_KEYS = ("scheme", "scheme_state", "games")


def make_scheme(
    config: SchemeConfig, *, seed: int = 0, snapshot_dir: str | Path | None = None
) -> OpponentScheme:
    """The scheme a config describes; `seed` seeds its RNG (the League's draws), and a
    League writes its snapshots to `snapshot_dir` when given (`league.store`)."""
    if isinstance(config, SelfPlayConfig):
        return SelfPlay(config)
    if isinstance(config, PolyakConfig):
        return PolyakOpponent(config)
    if isinstance(config, LeagueConfig):
        return League(config, seed=seed, snapshot_dir=snapshot_dir)
    if isinstance(config, FixedConfig):
        return FixedOpponent(config)
    raise TypeError(
        "config must be a SelfPlayConfig, PolyakConfig, LeagueConfig or FixedConfig, "
        f"got {type(config)}"
    )


@dataclass(frozen=True)
class OpponentWeights:
    """An opponent's current weights and the choice (with the version) they belong to."""

    choice: OpponentChoice
    weights: Weights | None  # None for LATEST and HANDCRAFTED opponents


class LeagueManager:
    """Holds one opponent scheme, takes game results in batches and serves opponents.

    Besides forwarding to the scheme it counts the games recorded against each opponent
    (`league/games/<id>`, `league/games_total`), and its `state_dict` holds the scheme's
    whole state, so a checkpoint restores the league exactly.
    """

    def __init__(self, scheme: OpponentScheme) -> None:
        self._scheme = scheme
        self._games: Counter[str] = Counter()

    @property
    def scheme(self) -> OpponentScheme:
        return self._scheme

    def sample(self) -> OpponentChoice:
        """The opponent of the next games."""
        return self._scheme.sample()

    def fetch_weights(self, opponent_id: str) -> OpponentWeights:
        """The weights of `opponent_id` now, with the version they have (may be newer than a
        sampled choice's: the Polyak opponent moves with every learner update)."""
        return OpponentWeights(
            choice=self._scheme.describe(opponent_id),
            weights=self._scheme.opponent_weights(opponent_id),
        )

    def opponent(self, choice: OpponentChoice) -> tuple[OpponentChoice, Weights | None]:
        """A sampled `choice` as a worker plays it now: `fetch_weights` of its id."""
        served = self.fetch_weights(choice.opponent_id)
        return served.choice, served.weights

    def record(self, results: Sequence[GameResult]) -> None:
        """Takes a batch of finished games from a worker."""
        self._scheme.record(results)
        self._games.update(result.opponent_id for result in results)

    def on_learner_update(self, weights: Weights, iteration: int) -> None:
        self._scheme.on_learner_update(weights, iteration)

    def games_played(self) -> dict[str, int]:
        """Games recorded against each opponent so far (including ones that left the league)."""
        return dict(self._games)

    def metrics(self) -> dict[str, float]:
        out = self._scheme.metrics()
        out[METRIC_GAMES_TOTAL] = float(self._games.total())
        for opponent_id, games in sorted(self._games.items()):
            out[metric_games(opponent_id)] = float(games)
        return out

    def state_dict(self) -> StateDict:
        return {
            "scheme": type(self._scheme).__name__,
            "scheme_state": self._scheme.state_dict(),
            "games": dict(self._games),
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        check_keys(state, _STATE_KEYS, "LeagueManager")
        name = type(self._scheme).__name__
        if state["scheme"] != name:
            raise ValueError(
                f"the checkpoint holds a {state['scheme']} scheme, this manager a {name}"
            )
        self._scheme.load_state_dict(state["scheme_state"])
        self._games = Counter({str(k): int(v) for k, v in state["games"].items()})
