"""Opponent schemes: self-play, a Polyak-averaged opponent with freezing, and a league of
past snapshots sampled with p ∝ w^ψ, and a fixed handcrafted opponent. Plain seeded,
checkpointable classes (no Ray here)."""

from league.config import (
    FixedConfig,
    LeagueConfig,
    PolyakConfig,
    SchemeConfig,
    SelfPlayConfig,
    config_from_dict,
)
from league.core import (
    LATEST_ID,
    POLYAK_ID,
    GameResult,
    OpponentChoice,
    OpponentKind,
    OpponentScheme,
    Weights,
    handcrafted_id,
    is_handcrafted_id,
    snapshot_id,
)
from league.fixed import FixedOpponent
from league.formulas import (
    game_outcome,
    polyak_update,
    sampling_probabilities,
    windowed_mean,
    windowed_win_rate,
)
from league.manager import LeagueManager, OpponentWeights, make_scheme
from league.polyak import PolyakOpponent
from league.self_play import SelfPlay
from league.snapshots import League

__all__ = [
    "LATEST_ID",
    "POLYAK_ID",
    "FixedConfig",
    "FixedOpponent",
    "GameResult",
    "League",
    "LeagueConfig",
    "LeagueManager",
    "OpponentChoice",
    "OpponentKind",
    "OpponentScheme",
    "OpponentWeights",
    "PolyakConfig",
    "PolyakOpponent",
    "SchemeConfig",
    "SelfPlay",
    "SelfPlayConfig",
    "Weights",
    "config_from_dict",
    "game_outcome",
    "handcrafted_id",
    "is_handcrafted_id",
    "make_scheme",
    "polyak_update",
    "sampling_probabilities",
    "snapshot_id",
    "windowed_mean",
    "windowed_win_rate",
]
