"""The league: past snapshots of the policy, sampled by how well they do against it."""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from league.checkpoint import (
    check_keys,
    make_rng,
    new_window,
    rng_state,
    set_rng_state,
)
from league.config import LeagueConfig
from league.core import (
    LATEST_ID,
    METRIC_SIZE,
    GameResult,
    OpponentChoice,
    OpponentKind,
    StateDict,
    Weights,
    handcrafted_id,
    metric_p,
    metric_win_rate,
    snapshot_id,
)
from league.formulas import sampling_probabilities, windowed_win_rate
from league.single import is_new_iteration
from league.store import SnapshotStore, WeightsRef

logger = logging.getLogger(__name__)

_STATE_KEYS = ("rng", "latest_iteration", "last_snapshot_iteration", "members", "evicted")
_MEMBER_KEYS = ("choice", "weights", "outcomes")


@dataclass
class _Member:
    choice: OpponentChoice
    weights: WeightsRef | None  # WEIGHTS members only: in memory or a file (`SnapshotStore`)
    outcomes: deque[float]  # the learner's last `window` outcomes against it, oldest first


class League:
    """Opponent i is drawn with p_i = w_i^ψ / Σ_j w_j^ψ by the league's own seeded RNG; the
    settings named below are the fields of its `LeagueConfig`.

    - Members: the fixed ones first — the handcrafted teams of `handcrafted` (ids
      `bot_<name>`, `OpponentKind.HANDCRAFTED`) and, with `include_latest`, the latest policy
      (`latest`, `OpponentKind.LATEST`) — then the snapshots in the order they joined.
    - Snapshots: the first `on_learner_update` (iteration 0, the initial policy) takes one, and
      so does every update at least `snapshot_every` iterations after the last snapshot
      (iterations 0, 10, 20, ... when every iteration is published). A snapshot has id
      `snapshot_<iteration>` and version `iteration`. With `max_size`, the oldest snapshot
      leaves when one too many is held; results that still arrive for it are dropped. With
      `keep_first` the oldest snapshot held (the first, when the run had it from the start:
      with `init_from`, the team the run started from) never leaves, so the learner keeps
      playing the team it must stay ahead of while p_i says it still loses to it.
    - w_i is member i's win rate against the current policy over its last `window` games
      (1 − the learner's mean outcome; draws count 0.5), held at 0.5 until its window holds
      `min_games` games. A member the learner always beats has w_i = 0 and is no longer drawn.
    """

    def __init__(
        self, config: LeagueConfig, *, seed: int = 0, snapshot_dir: str | Path | None = None
    ) -> None:
        """`seed` seeds the draws; `snapshot_dir`: write each snapshot there once and read it
        back on demand (`league.store`), None keeps them in memory and in the state dict."""
        self._store = SnapshotStore(snapshot_dir)
        self.config = config
        self._rng = make_rng(seed)
        self._latest_iteration: int | None = None
        self._last_snapshot_iteration: int | None = None
        self._members: list[_Member] = []
        self._index: dict[str, int] = {}  # opponent id -> position in `_members`
        self._win_rates: list[float] = []  # [K] w_i, kept in step with `_members`
        self._p: np.ndarray | None = None  # [K] cached p_i, None when stale
        self._evicted: set[str] = set()  # ids of snapshots that left
        for choice in self._fixed_choices():
            self._add(choice, weights=None, outcomes=())

    @property
    def member_ids(self) -> list[str]:
        return [member.choice.opponent_id for member in self._members]

    def win_rates(self) -> dict[str, float]:
        """w_i of each member, in member order."""
        return dict(zip(self.member_ids, self._win_rates, strict=True))

    def probabilities(self) -> dict[str, float]:
        """p_i of each member, in member order (empty while the league is empty)."""
        if not self._members:
            return {}
        return dict(zip(self.member_ids, self._probabilities().tolist(), strict=True))

    def sample(self) -> OpponentChoice:
        if not self._members:
            raise RuntimeError(
                "the league is empty: call on_learner_update with the initial policy "
                "(iteration 0) first, or configure handcrafted members"
            )
        p = self._probabilities()  # [K]
        return self._members[int(self._rng.choice(p.size, p=p))].choice

    def describe(self, opponent_id: str) -> OpponentChoice:
        if opponent_id not in self._index:
            raise KeyError(f"{opponent_id!r} is not in the league; members: {self.member_ids}")
        return self._members[self._index[opponent_id]].choice

    def opponent_weights(self, opponent_id: str) -> Weights | None:
        self.describe(opponent_id)
        ref = self._members[self._index[opponent_id]].weights
        return None if ref is None else self._store.get(ref)

    def record(self, results: Sequence[GameResult]) -> None:
        for result in results:
            if result.opponent_id not in self._index and result.opponent_id not in self._evicted:
                raise ValueError(
                    f"result for {result.opponent_id!r}, which was never in the league; "
                    f"members: {self.member_ids}"
                )
        touched: set[int] = set()  # member positions with new results
        for result in results:
            i = self._index.get(result.opponent_id)
            if i is None:
                logger.debug("dropping a result for evicted %s", result.opponent_id)
                continue
            self._members[i].outcomes.append(result.outcome)
            touched.add(i)
        for i in touched:
            self._win_rates[i] = self._win_rate(self._members[i])
        if touched:
            self._p = None

    def on_learner_update(self, weights: Weights, iteration: int) -> None:
        if not is_new_iteration(latest=self._latest_iteration, iteration=iteration, logger=logger):
            return
        self._latest_iteration = iteration
        last = self._last_snapshot_iteration
        if last is not None and iteration - last < self.config.snapshot_every:
            return
        self._last_snapshot_iteration = iteration
        choice = OpponentChoice(
            opponent_id=snapshot_id(iteration), kind=OpponentKind.WEIGHTS, version=iteration
        )
        self._add(choice, weights=self._store.put(choice.opponent_id, weights), outcomes=())
        logger.info(
            "snapshot of iteration %d joins the league (%d members)", iteration, len(self._members)
        )
        self._evict_to_max_size()

    def metrics(self) -> dict[str, float]:
        out = {METRIC_SIZE: float(len(self._members))}
        for opponent_id, p in self.probabilities().items():
            out[metric_p(opponent_id)] = p
        for opponent_id, w in self.win_rates().items():
            out[metric_win_rate(opponent_id)] = w
        return out

    def state_dict(self) -> StateDict:
        return {
            "rng": rng_state(self._rng),
            "latest_iteration": self._latest_iteration,
            "last_snapshot_iteration": self._last_snapshot_iteration,
            "members": [
                {
                    "choice": member.choice.to_state(),
                    "weights": None
                    if member.weights is None
                    else self._store.saved(member.weights),
                    "outcomes": list(member.outcomes),
                }
                for member in self._members
            ],
            "evicted": sorted(self._evicted),
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restores a `state_dict()`.

        The members come from the state; the fixed ones must match this league's config
        (`handcrafted`, `include_latest`). Hyperparameters come from the config: windows are
        cut to the last `window` games, and `max_size` evicts the oldest extra snapshots.
        """
        check_keys(state, _STATE_KEYS, "League")
        for member_state in state["members"]:
            check_keys(member_state, _MEMBER_KEYS, "League member")
        choices = [OpponentChoice.from_state(m["choice"]) for m in state["members"]]
        fixed = [c for c in choices if c.kind is not OpponentKind.WEIGHTS]
        if fixed != self._fixed_choices():
            raise ValueError(
                f"the checkpoint's fixed members {[c.opponent_id for c in fixed]} differ from "
                f"this league's {[c.opponent_id for c in self._fixed_choices()]} "
                "(LeagueConfig.handcrafted and include_latest must match the saved run)"
            )
        set_rng_state(self._rng, state["rng"])
        self._latest_iteration = state["latest_iteration"]
        self._last_snapshot_iteration = state["last_snapshot_iteration"]
        self._members, self._index, self._win_rates, self._p = [], {}, [], None
        for choice, member_state in zip(choices, state["members"], strict=True):
            self._add(
                choice,
                weights=self._restored(choice.opponent_id, member_state["weights"]),
                outcomes=member_state["outcomes"],
            )
        self._evicted = set(state["evicted"])
        self._evict_to_max_size()

    def _restored(self, opponent_id: str, saved: WeightsRef | None) -> WeightsRef | None:
        """A saved member's weights: a file is checked and kept where it is; weights saved
        in the state (memory leagues, older checkpoints) go into this league's store."""
        if isinstance(saved, str):
            self._store.check(saved)
            return saved
        return None if saved is None else self._store.put(opponent_id, saved)

    def _fixed_choices(self) -> list[OpponentChoice]:
        choices = [
            OpponentChoice(
                opponent_id=handcrafted_id(name), kind=OpponentKind.HANDCRAFTED, team_name=name
            )
            for name in self.config.handcrafted
        ]
        if self.config.include_latest:
            choices.append(OpponentChoice(opponent_id=LATEST_ID, kind=OpponentKind.LATEST))
        return choices

    def _add(
        self, choice: OpponentChoice, *, weights: WeightsRef | None, outcomes: Iterable[float]
    ) -> None:
        if choice.opponent_id in self._index:
            raise ValueError(f"{choice.opponent_id!r} is already in the league")
        member = _Member(
            choice=choice, weights=weights, outcomes=new_window(self.config.window, outcomes)
        )
        self._index[choice.opponent_id] = len(self._members)
        self._members.append(member)
        self._win_rates.append(self._win_rate(member))
        self._p = None

    def _evict_to_max_size(self) -> None:
        max_size = self.config.max_size
        snapshots = [
            i for i, m in enumerate(self._members) if m.choice.kind is OpponentKind.WEIGHTS
        ]
        if max_size is None or len(snapshots) <= max_size:
            return
        excess = len(snapshots) - max_size
        leaving = snapshots[1:] if self.config.keep_first else snapshots
        drop = set(leaving[:excess])  # the oldest (after the first, with keep_first)
        for i in sorted(drop):
            self._evicted.add(self._members[i].choice.opponent_id)
            logger.info("%s leaves the league", self._members[i].choice.opponent_id)
        keep = [i for i in range(len(self._members)) if i not in drop]
        self._members = [self._members[i] for i in keep]
        self._win_rates = [self._win_rates[i] for i in keep]
        self._index = {m.choice.opponent_id: i for i, m in enumerate(self._members)}
        self._p = None

    def _win_rate(self, member: _Member) -> float:
        return windowed_win_rate(
            learner_outcomes=member.outcomes,
            window=self.config.window,
            min_games=self.config.min_games,
        )

    def _probabilities(self) -> np.ndarray:
        if self._p is None:
            self._p = sampling_probabilities(
                win_rates=np.asarray(self._win_rates), psi=self.config.psi
            )  # [K]
        return self._p
