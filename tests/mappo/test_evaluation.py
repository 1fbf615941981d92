"""Evaluation: `summarise` on hand-worked goals, handcrafted matches, a policy on either side;
on the RoboCup server (skipped without rcssserver) the rcss naive team against a bot and a
policy."""

from __future__ import annotations

import math
import shutil
from typing import Any

import numpy as np
import pytest
import torch

from football_env.params import AWAY, HOME, EnvParams
from football_env.state import EnvState
from football_env.vector_env import VectorFootballEnv
from mappo.algorithm.players import ScriptedPlayer, make_player
from mappo.config.learning import NetworkConfig
from mappo.config.simulator import SimulatorConfig
from mappo.evaluation.games import EvalResult, evaluate, play_match, summarise
from mappo.networks import Policy

NET = NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16)


def test_summarise_wins_and_draws() -> None:
    # goals 2-1, 0-0, 1-1, 3-0: outcomes 1, 0.5, 0.5, 1 -> W 2, D 2, L 0, mean 0.75.
    # Deviations ±0.25: sample variance 4 · 0.0625 / 3 = 0.083333, std 0.288675,
    # stderr = 0.288675 / sqrt(4) = 0.144338.
    result = summarise(np.array([2, 0, 1, 3]), np.array([1, 0, 1, 0]))
    assert (result.games, result.wins, result.draws, result.losses) == (4, 2, 2, 0)
    assert result.score == 0.75
    assert result.score_stderr == pytest.approx(0.144338, abs=1e-6)
    assert (result.goals_for, result.goals_against) == (1.5, 0.5)


def test_summarise_a_win_a_draw_and_a_loss() -> None:
    # goals 0-1, 1-1, 2-0: outcomes 0, 0.5, 1 -> mean 0.5, sample std 0.5,
    # stderr = 0.5 / sqrt(3) = 0.288675.
    result = summarise(np.array([0, 1, 2]), np.array([1, 1, 0]))
    assert (result.wins, result.draws, result.losses) == (1, 1, 1)
    assert result.score == 0.5
    assert result.score_stderr == pytest.approx(0.288675, abs=1e-6)
    assert (result.goals_for, result.goals_against) == (1.0, 2 / 3)


def test_summarise_one_game_has_no_stderr() -> None:
    result = summarise(np.array([0]), np.array([2]))
    assert (result.games, result.losses, result.score) == (1, 1, 0.0)
    assert math.isnan(result.score_stderr)


def test_as_metrics_names_and_fractions() -> None:
    result = summarise(np.array([2, 0, 1, 3]), np.array([1, 0, 1, 0]))
    assert result.as_metrics("naive") == {
        "eval/naive/score": 0.75,
        "eval/naive/win": 0.5,
        "eval/naive/draw": 0.5,
        "eval/naive/loss": 0.0,
        "eval/naive/goals_for": 1.5,
        "eval/naive/goals_against": 0.5,
        "eval/naive/voided": 0.0,
    }


def check_counts(result: EvalResult, games: int) -> None:
    assert result.games == games
    assert result.wins + result.draws + result.losses == games
    assert result.score == pytest.approx((result.wins + 0.5 * result.draws) / games)


def test_naive_beats_random_from_either_side() -> None:
    home = evaluate("naive", "random", games=8, team_size=1, seed=0)
    check_counts(home, 8)
    assert home.score >= 0.75
    assert home.wins > home.losses
    assert home.goals_for > home.goals_against
    away = evaluate("random", "naive", games=8, team_size=1, seed=0)
    check_counts(away, 8)
    assert away.score <= 0.25
    assert away.goals_against > away.goals_for


def test_evaluation_is_reproducible_from_its_seed() -> None:
    first = evaluate("random", "random", games=4, team_size=1, seed=3)
    assert evaluate("random", "random", games=4, team_size=1, seed=3) == first


def test_a_policy_plays_either_side() -> None:
    """A random-init policy loses to `naive` whether it plays home or away."""
    torch.manual_seed(0)
    policy = Policy(NET).eval()
    home = evaluate(policy, "naive", games=4, team_size=1, seed=1)
    check_counts(home, 4)
    assert home.goals_against > home.goals_for
    away = evaluate("naive", policy, games=4, team_size=1, seed=1)
    check_counts(away, 4)
    assert away.goals_for > away.goals_against
    both = evaluate(policy, policy, games=2, team_size=2, seed=1, deterministic=True)
    check_counts(both, 2)
    assert evaluate(policy, policy, games=2, team_size=2, seed=1, deterministic=True) == both


def test_params_set_the_game_and_shaping_does_not_matter() -> None:
    params = EnvParams(team_sizes=(2, 1), episode_length=60)
    shaped = evaluate("naive", "random", games=3, params=params)
    check_counts(shaped, 3)
    assert evaluate("naive", "random", games=3, params=params.replace(shaping=False)) == shaped


def test_team_size_or_params_is_required() -> None:
    with pytest.raises(ValueError, match="team_size or params"):
        evaluate("naive", "random", games=2)


def test_play_match_shows_every_step_before_it_is_played() -> None:
    """`on_step` sees the state each action was chosen in (t = 0 .. L - 1) and both sides'
    actions; the final scores are those `evaluate` summarises."""
    params = EnvParams(team_sizes=(2, 1), episode_length=20)
    seen: list[tuple[int, tuple[int, ...], tuple[int, ...], np.ndarray]] = []

    def on_step(state: EnvState, actions: tuple[np.ndarray, np.ndarray]) -> None:
        seen.append((int(state.t[0]), actions[HOME].shape, actions[AWAY].shape, state.pos.copy()))

    final, void = play_match("naive", "random", params=params, games=3, seed=5, on_step=on_step)
    assert not void.any()
    assert [t for t, *_ in seen] == list(range(20))
    assert {(h, a) for _, h, a, _ in seen} == {((3, 2, 2), (3, 1, 2))}
    assert not np.array_equal(seen[0][3], seen[-1][3])  # the players moved
    result = evaluate("naive", "random", games=3, params=params, seed=5)
    assert final.shape == (3, 2)
    assert (result.goals_for, result.goals_against) == (final[:, 0].mean(), final[:, 1].mean())


# -- on the RoboCup server -----------------------------------------------------------------

RCSS = SimulatorConfig(name="rcss")
on_the_server = pytest.mark.skipif(
    shutil.which("rcssserver") is None, reason="rcssserver is not on PATH"
)


def test_rcss_naive_plays_on_the_server_only() -> None:
    with pytest.raises(ValueError, match="'rcss_naive': the rcss naive team and external teams"):
        evaluate(Policy(NET), "rcss_naive", games=1, team_size=1)
    with pytest.raises(ValueError, match=r"simulator\.name=rcss"):
        play_match("rcss_naive", "naive", params=EnvParams.for_team_size(1), games=1)
    player = make_player(
        "rcss_naive", params=EnvParams.for_team_size(2), team=AWAY, num_games=3, on_server=True
    )
    assert isinstance(player, ScriptedPlayer)  # zeros for the actions the server env ignores
    assert player.act({}, np.ones(3, dtype=bool)).tolist() == np.zeros((3, 2, 2)).tolist()


@on_the_server
def test_rcss_naive_beats_random_on_the_server() -> None:
    params = EnvParams.for_team_size(1, episode_length=300)
    result = evaluate("rcss_naive", "random", games=2, params=params, simulator=RCSS)
    check_counts(result, 2)
    assert result.goals_for > result.goals_against
    assert result.wins >= 1


@on_the_server
def test_a_policy_against_rcss_naive_shows_every_step_of_the_true_state() -> None:
    """`on_step` on the server: the true state each action was chosen in and the actions as
    played, the rcss naive team's from its commands; W/D/L follow the final scores."""
    params = EnvParams.for_team_size(1, episode_length=200)
    seen: list[tuple[int, np.ndarray, np.ndarray]] = []

    def on_step(state: EnvState, actions: tuple[np.ndarray, np.ndarray]) -> None:
        seen.append((int(state.t[0]), actions[HOME].copy(), actions[AWAY].copy()))

    torch.manual_seed(0)
    policy = Policy(NET).eval()
    final, _ = play_match(
        policy, "rcss_naive", params=params, games=1, seed=2, simulator=RCSS, on_step=on_step
    )
    assert final.shape == (1, 2)
    assert [t for t, *_ in seen] == list(range(200))
    home = np.concatenate([h for _, h, _ in seen])  # [200, 1, 2] the policy's, clipped
    away = np.concatenate([a for _, _, a in seen])  # the naive team's dashes and turns
    assert np.abs(home).max() <= 1.0
    assert np.abs(home).sum() > 0
    assert away[..., 0].max() == 1.0  # a full dash
    result = summarise(final[:, HOME].astype(float), final[:, AWAY].astype(float))
    check_counts(result, 1)
    outcome = {1: "wins", 0: "draws", -1: "losses"}[int(np.sign(final[0, 0] - final[0, 1]))]
    assert getattr(result, outcome) == 1


def test_on_the_server_an_evaluation_plays_eval_servers_games_at_a_time(monkeypatch) -> None:
    """25 games with `eval_servers=10`: batches of 10, 10 and 5 games (one server each),
    each from its own seed; football_env plays all 25 at once."""
    from mappo.evaluation import games

    batches: list[tuple[str, int, int]] = []

    def make(simulator: SimulatorConfig, num_games: int, params, *, seed, **_) -> Any:
        batches.append((simulator.name, num_games, seed))
        return VectorFootballEnv(num_games, params, seed=seed)  # football_env stands in

    monkeypatch.setattr(games, "make_vector_env", make)
    params = EnvParams.for_team_size(1).replace(episode_length=20)
    server = SimulatorConfig(name="rcss", eval_servers=10)
    result = evaluate("naive", "random", games=25, params=params, seed=3, simulator=server)
    assert [(name, size) for name, size, _ in batches] == [("rcss", 10), ("rcss", 10), ("rcss", 5)]
    assert len({seed for *_, seed in batches}) == 3
    assert result.games == 25
    batches.clear()
    evaluate("naive", "random", games=25, params=params, seed=3)
    assert [(name, size) for name, size, _ in batches] == [("football_env", 25)]


def test_eval_servers_must_be_positive() -> None:
    with pytest.raises(ValueError, match="eval_servers must be >= 1, got 0"):
        SimulatorConfig(name="rcss", eval_servers=0)


def test_a_game_cut_short_by_a_server_fault_is_void_and_replayed(faulty_games) -> None:
    params = EnvParams.for_team_size(1).replace(episode_length=20)
    clean = evaluate("naive", "random", games=4, params=params, seed=3)
    faulty_games(1)
    result = evaluate("naive", "random", games=4, params=params, seed=3)
    assert result.games == 4  # three of the first batch, one replayed
    assert result.voided == 1
    assert result.as_metrics("random")["eval/random/voided"] == 1.0
    assert clean.voided == 0


def test_games_that_keep_failing_are_no_result(faulty_games, caplog) -> None:
    """Every round, replays included, loses its game 0: after `MAX_REPLAYS` rounds there are
    2 of the 3 games asked, and that is no result (as in a tournament), not a short one."""
    from mappo.evaluation.games import MAX_REPLAYS, ServerFaultError

    params = EnvParams.for_team_size(1).replace(episode_length=20)
    faulty_games(10)
    with pytest.raises(ServerFaultError) as error:
        evaluate("naive", "random", games=3, params=params, seed=3)
    assert str(error.value) == (
        f"random: server faults cut games short in {MAX_REPLAYS + 1} rounds of 3 games; "
        "2 of them counted, no result"
    )


def test_the_void_games_warning_is_one_line(faulty_games, caplog) -> None:
    params = EnvParams.for_team_size(1).replace(episode_length=20)
    faulty_games(1)
    with caplog.at_level("WARNING"):
        evaluate("naive", "random", games=4, params=params, seed=3)
    assert [r.getMessage() for r in caplog.records] == [
        "1 game against random cut short by server faults: void, and played again (4 counted)"
    ]
