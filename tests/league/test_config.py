"""Config validation: clear errors naming the key and the values it allows."""

from typing import Any

import pytest

from league.config import LeagueConfig, PolyakConfig, SelfPlayConfig, config_from_dict
from league.polyak import PolyakOpponent
from league.snapshots import League


@pytest.mark.parametrize(
    ("config_type", "kwargs", "match"),
    [
        (LeagueConfig, {"psi": -0.5}, r"LeagueConfig\.psi must be a finite number >= 0"),
        (LeagueConfig, {"psi": float("inf")}, r"LeagueConfig\.psi"),
        (LeagueConfig, {"window": 0}, r"LeagueConfig\.window must be an integer >= 1"),
        (
            LeagueConfig,
            {"min_games": 2000},
            r"LeagueConfig\.min_games must be in \[0, window=1000\]",
        ),
        (
            LeagueConfig,
            {"snapshot_every": 0},
            r"LeagueConfig\.snapshot_every must be an integer >= 1",
        ),
        (LeagueConfig, {"max_size": 0}, r"LeagueConfig\.max_size must be an integer >= 1"),
        (
            LeagueConfig,
            {"include_latest": "yes"},
            r"LeagueConfig\.include_latest must be true or false",
        ),
        (
            LeagueConfig,
            {"keep_first": 1},
            r"LeagueConfig\.keep_first must be true or false",
        ),
        (
            LeagueConfig,
            {"keep_first": True, "max_size": 1},
            r"LeagueConfig\.max_size must be >= 2 with keep_first",
        ),
        (
            LeagueConfig,
            {"handcrafted": ("naive", "naive")},
            r"LeagueConfig\.handcrafted must be distinct",
        ),
        (LeagueConfig, {"handcrafted": ("",)}, r"LeagueConfig\.handcrafted"),
        (PolyakConfig, {"alpha": 0.0}, r"PolyakConfig\.alpha must be a number in \(0, 1\]"),
        (PolyakConfig, {"alpha": 1.5}, r"PolyakConfig\.alpha must be a number in \(0, 1\]"),
        (
            PolyakConfig,
            {"freeze_threshold": 1.1},
            r"PolyakConfig\.freeze_threshold must be a number in \[0, 1\]",
        ),
        (PolyakConfig, {"freeze_threshold": -0.1}, r"PolyakConfig\.freeze_threshold"),
        (PolyakConfig, {"window": 0}, r"PolyakConfig\.window must be an integer >= 1"),
        (PolyakConfig, {"window": 2.5}, r"PolyakConfig\.window must be an integer"),
        (PolyakConfig, {"min_games": -1}, r"PolyakConfig\.min_games must be an integer >= 0"),
        (SelfPlayConfig, {"window": True}, r"SelfPlayConfig\.window must be an integer"),
    ],
)
def test_invalid_values_name_key_and_allowed_values(
    config_type: type, kwargs: dict[str, Any], match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        config_type(**kwargs)


def test_schemes_are_built_from_their_validated_config_whole() -> None:
    with pytest.raises(ValueError, match=r"LeagueConfig\.psi"):
        League(LeagueConfig(psi=-1.0))
    with pytest.raises(ValueError, match=r"PolyakConfig\.alpha"):
        PolyakOpponent(PolyakConfig(alpha=2.0))
    league, polyak = LeagueConfig(psi=1.0, snapshot_every=3), PolyakConfig(alpha=0.5)
    assert League(league, seed=3).config is league
    assert PolyakOpponent(polyak).config is polyak


def test_defaults_are_the_papers() -> None:
    league = LeagueConfig()
    assert (league.snapshot_every, league.psi, league.window, league.min_games) == (
        10,
        2.0,
        1000,
        100,
    )
    polyak = PolyakConfig()
    assert (polyak.alpha, polyak.freeze_threshold) == (0.01, 0.55)


def test_config_from_dict() -> None:
    config = config_from_dict({"name": "league", "psi": 1.0, "handcrafted": ["naive"]})
    assert config == LeagueConfig(psi=1.0, handcrafted=("naive",))
    assert config_from_dict({"name": "polyak"}) == PolyakConfig()
    assert config_from_dict({"name": "self_play", "window": 5}) == SelfPlayConfig(window=5)


def test_config_from_dict_rejects_unknown_names_and_keys() -> None:
    with pytest.raises(
        ValueError, match=r"name='leage' is not one of \['fixed', 'league', 'polyak', 'self_play'\]"
    ):
        config_from_dict({"name": "leage"})
    with pytest.raises(
        ValueError,
        match=r"unknown keys \['alpha'\] for opponent scheme 'league'; allowed: \['snapshot_every'",
    ):
        config_from_dict({"name": "league", "alpha": 0.1})
