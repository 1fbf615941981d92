"""The tournament engine: team entries, the schedule and its seeds, records that count every
game from both sides, metrics against a plain loop over a replay of the same games, the
handcrafted teams' order at 11v11, a checkpoint trained at 2v2 playing 3v3, Ray tasks
giving exactly the local result, and `rcss_naive` on the RoboCup server (skipped without
rcssserver)."""

from __future__ import annotations

import dataclasses
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from specs import small_spec

from football_env.params import AWAY, HOME, EnvParams
from football_env.state import EnvState
from mappo.algorithm.learner import Learner
from mappo.config.learning import NetworkConfig
from mappo.config.simulator import SimulatorConfig
from mappo.evaluation import team_metrics as T
from mappo.evaluation.analysis import tables
from mappo.evaluation.contestants import (
    Contestant,
    TeamError,
    TeamSpec,
    check_simulator,
    check_source,
    load_contestant,
    parse_team,
)
from mappo.evaluation.games import ServerFaultError, play_match
from mappo.evaluation.tournament import Chunk, play_chunk, run_tournament, schedule, to_canonical
from mappo.loop.checkpoint import CheckpointError, save_checkpoint, with_config
from mappo.networks.policy import Policy

NET = NetworkConfig(hidden_size=16, embed_size=8, num_heads=2, lstm_size=8)
SHORT_1V1 = EnvParams(team_sizes=(1, 1), episode_length=40)


def bots(*names: str) -> list[Contestant]:
    return [load_contestant(parse_team(name)) for name in names]


# -- team entries ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("naive", TeamSpec("naive", "naive")),
        ("league=runs/a/checkpoints", TeamSpec("league", "runs/a/checkpoints")),
        ("league:runs/a", TeamSpec("league", "runs/a")),
        ("l3=runs/a@nearest3", TeamSpec("l3", "runs/a", 3)),
        ("naive@nearest1", TeamSpec("naive@nearest1", "naive", 1)),
        ("runs/a.pt", TeamSpec("runs/a.pt", "runs/a.pt")),
        (" x = runs/b=c ", TeamSpec("x", " runs/b=c", None)),  # only the first `=` cuts
    ],
)
def test_parse_team(text: str, expected: TeamSpec) -> None:
    assert parse_team(text) == expected


def test_parse_team_rejects_empty_parts() -> None:
    with pytest.raises(TeamError, match="label"):
        parse_team("=runs/a")
    with pytest.raises(TeamError, match="names no team"):
        parse_team("league=")


def test_load_contestant_errors(tmp_path: Path) -> None:
    with pytest.raises(TeamError, match="not one of the handcrafted teams"):
        load_contestant(parse_team("naïve"))
    with pytest.raises(CheckpointError, match="no checkpoint_"):
        load_contestant(parse_team(f"empty={tmp_path}"))
    assert load_contestant(parse_team("teamwork@nearest2")) == Contestant(
        "teamwork@nearest2", "teamwork", 2
    )


# -- schedule --------------------------------------------------------------------------


def test_schedule_swaps_sides_and_cuts_batches() -> None:
    chunks = schedule(["a", "b", "c"], games=5, batch=2, seed=0)
    # per pair: 3 games with the first team home (chunks of 2 and 1), 2 away (one chunk);
    # the first label sorts first, so it is home in the odd game
    assert len(chunks) == 3 * 3
    for pair in ((0, 1), (0, 2), (1, 2)):
        mine = [c for c in chunks if c.pair == pair]
        assert [(c.first_home, c.index, c.games) for c in mine] == [
            (True, 0, 2),
            (True, 1, 1),
            (False, 0, 2),
        ]
    assert len({c.seed for c in chunks}) == len(chunks)
    # a pairing's seeds depend on its labels and sides only, not on the other teams or order
    other = schedule(["c", "x", "a"], games=5, batch=2, seed=0)
    ac = [(c.games, c.seed) for c in chunks if c.pair == (0, 2)]
    ca = [(c.games, c.seed) for c in other if c.pair == (0, 2)]  # c first: sides swapped
    assert sorted(ac) == sorted(ca)
    flipped = schedule(["b", "a"], games=5, batch=2, seed=0)
    assert [(c.first_home, c.games) for c in flipped] == [(True, 2), (False, 2), (False, 1)]
    assert {c.seed for c in schedule(["a", "b"], games=5, batch=2, seed=1)}.isdisjoint(
        c.seed for c in chunks
    )


def test_to_canonical() -> None:
    points = np.array([[10.0, -5.0]])
    np.testing.assert_array_equal(to_canonical(points, HOME), points)
    np.testing.assert_array_equal(to_canonical(points, AWAY), [[-10.0, 5.0]])


# -- records ---------------------------------------------------------------------------


def test_every_game_counts_from_both_sides() -> None:
    result = run_tournament(
        bots("random", "naive", "teamwork"), params=SHORT_1V1, games=7, batch=2, seed=3
    )
    mean, _, games = tables.outcome_matrix(result)
    off_diagonal = ~np.eye(3, dtype=bool)
    assert (games[off_diagonal] == 7).all()
    np.testing.assert_allclose((mean + mean.T)[off_diagonal], 1.0, atol=1e-12)
    for a in result.labels:
        for b in result.opponents(a):
            ab, ba = result.record(a, b), result.record(b, a)
            np.testing.assert_array_equal(ab.goals, ba.goals[:, ::-1])
            np.testing.assert_array_equal(ab.outcomes, 1.0 - ba.outcomes)
            assert ab.metrics.shape == (7, len(T.STEP_METRICS))
            # each shirt is counted once per step of every game
            assert (ab.positions.sum(axis=(1, 2)) == 7 * SHORT_1V1.episode_length).all()
    for _, _, n, wins, draws, losses in tables.wdl_rows(result):
        assert wins + draws + losses == n == 7
    assert result.positions("naive").sum() == 2 * 7 * SHORT_1V1.episode_length


def test_a_pairing_does_not_depend_on_the_other_teams_or_their_order() -> None:
    pair = run_tournament(bots("naive", "random"), params=SHORT_1V1, games=4, batch=3, seed=1)
    trio = run_tournament(
        bots("random", "teamwork", "naive"), params=SHORT_1V1, games=4, batch=3, seed=1
    )
    for a, b in (("naive", "random"), ("random", "naive")):
        first, second = pair.record(a, b), trio.record(a, b)
        np.testing.assert_array_equal(np.sort(first.outcomes), np.sort(second.outcomes))
        np.testing.assert_array_equal(first.positions, second.positions)


def reference_metrics(
    states: list[tuple[np.ndarray, np.ndarray]], actions: list[np.ndarray], side: int
) -> np.ndarray:
    """Per-game step means of the metrics by plain loops: states [(pos [B, P, 2], ball
    [B, 2])] and the side's actions [B, N, 2] of every step."""
    n = actions[0].shape[1]
    players = range(n) if side == HOME else range(n, 2 * n)
    sign = 1.0 if side == HOME else -1.0  # the away team's frame is the world turned by pi
    games = actions[0].shape[0]
    out = np.zeros((games, len(T.STEP_METRICS)))
    for (pos, ball), action in zip(states, actions, strict=True):
        for g in range(games):
            me = [sign * pos[g, p] for p in players]
            b = sign * ball[g]
            a = np.clip(action[g], -1, 1)
            to_ball = [math.dist(p, b) for p in me]
            pairs = [math.dist(me[i], me[j]) for i in range(n) for j in range(i + 1, n)]
            row = {
                T.MOVE: np.mean(a[:, 0]),
                T.ROTATE: np.mean(a[:, 1]),
                T.ABS_ROTATE: np.mean(np.abs(a[:, 1])),
                T.BALL_DISTANCE: np.mean(to_ball),
                T.TEAMMATE_DISTANCE: np.mean(pairs),
                T.CLOSEST_TO_BALL: min(to_ball),
                T.CLOSEST_TO_OWN_GOAL: min(math.dist(p, (-50.0, 0.0)) for p in me),
                T.BALL_FORWARD: 1.0 if b[0] > 0.0 else 0.0,
            }
            out[g] += [row[m] for m in T.STEP_METRICS]
    return out / len(states)


def test_chunk_metrics_match_a_loop_over_the_replayed_games() -> None:
    params = EnvParams(team_sizes=(3, 3), episode_length=25)
    naive, teamwork = bots("naive", "teamwork")
    chunk = Chunk(pair=(0, 1), first_home=False, index=0, games=3, seed=11)  # naive away
    first, second = play_chunk(naive, teamwork, chunk, params=params)

    states: list[tuple[np.ndarray, np.ndarray]] = []
    actions: list[tuple[np.ndarray, np.ndarray]] = []

    def keep(state: EnvState, step_actions: tuple[np.ndarray, np.ndarray]) -> None:
        states.append((state.pos.copy(), state.ball_pos.copy()))
        actions.append((step_actions[HOME].copy(), step_actions[AWAY].copy()))

    final, _ = play_match("teamwork", "naive", params=params, games=3, seed=11, on_step=keep)
    np.testing.assert_array_equal(second.goals, final)  # teamwork was home
    np.testing.assert_array_equal(first.goals, final[:, ::-1])
    for record, side in ((second, HOME), (first, AWAY)):
        expected = reference_metrics(states, [a[side] for a in actions], side)
        np.testing.assert_allclose(record.metrics, expected, rtol=1e-9, atol=1e-9)


def test_handcrafted_teams_keep_their_order_at_11v11() -> None:
    # Over 200 full games teamwork beat naive 0.88 and naive beat random 1.0; 40 games per
    # pairing leave a wide margin (the standard error of 0.88 is about 0.04).
    result = run_tournament(
        bots("random", "naive", "teamwork"), params=EnvParams(), games=40, batch=40, seed=0
    )
    mean, _, _ = tables.outcome_matrix(result)
    random_, naive, teamwork = 0, 1, 2
    assert mean[teamwork, naive] > 0.65
    assert mean[naive, random_] > 0.95
    assert mean[teamwork, random_] > 0.95
    tm = T.STEP_METRICS.index(T.CLOSEST_TO_OWN_GOAL)
    # teamwork keeps a goalkeeper; naive's players all chase the ball
    assert result.record("teamwork", "naive").metrics[:, tm].mean() < 10.0
    assert result.record("naive", "teamwork").metrics[:, tm].mean() > 20.0


# -- checkpoints and Ray ---------------------------------------------------------------


def tiny_checkpoint(directory: Path, *, team_size: int) -> Path:
    """A checkpoint as mappo.train writes it, its run config saying `team_size` a side."""
    torch.manual_seed(0)
    learner = Learner(small_spec(network=NET), device="cpu")
    config = {"network": dataclasses.asdict(NET), "env": {"team_sizes": [team_size] * 2}}
    return save_checkpoint(directory, 3, with_config({"learner": learner.state_dict()}, config))


def test_a_checkpoint_trained_at_2v2_plays_3v3_with_the_nearest_filter(tmp_path: Path) -> None:
    tiny_checkpoint(tmp_path / "run" / "checkpoints", team_size=2)
    specs = [parse_team(f"small={tmp_path / 'run'}@nearest3"), parse_team("naive")]
    small, naive = (load_contestant(s) for s in specs)  # a run folder means its checkpoints/
    assert isinstance(small.who, Policy)
    assert small.nearest == 3
    assert small.trained_on is not None
    assert small.trained_on.team_sizes == (2, 2)
    params = EnvParams(team_sizes=(3, 3), episode_length=20)
    result = run_tournament([small, naive], params=params, games=2, batch=2, seed=0)
    record = result.record("small", "naive")
    assert record.games == 2
    assert record.positions.shape[0] == 3
    assert np.isfinite(record.metrics).all()


def test_ray_tasks_give_the_local_result(ray_cluster) -> None:
    from mappo.distributed.tournament import RayChunks

    teams = bots("random", "naive", "teamwork")
    local = run_tournament(teams, params=SHORT_1V1, games=3, batch=2, seed=2)
    dispatch = RayChunks(workers=2)
    remote = run_tournament(teams, params=SHORT_1V1, games=3, batch=2, seed=2, dispatch=dispatch)
    assert remote.labels == local.labels
    for key, record in local.records.items():
        np.testing.assert_array_equal(remote.records[key].goals, record.goals)
        np.testing.assert_array_equal(remote.records[key].metrics, record.metrics)
        np.testing.assert_array_equal(remote.records[key].positions, record.positions)


# -- on the RoboCup server -------------------------------------------------------------

RCSS = SimulatorConfig(name="rcss")


def test_rcss_naive_is_a_handcrafted_team_of_the_server_only() -> None:
    spec = parse_team("rcss_naive")
    assert spec.is_bot
    check_source(spec)  # no checkpoint path needed
    check_simulator(spec, RCSS)
    with pytest.raises(TeamError, match="team 'rcss_naive': the rcss naive team and external"):
        check_simulator(spec, SimulatorConfig())  # football_env
    with pytest.raises(TeamError, match=r"simulator\.name=rcss"):
        run_tournament(bots("rcss_naive", "naive"), params=SHORT_1V1, games=2, batch=2)


@pytest.mark.skipif(shutil.which("rcssserver") is None, reason="rcssserver is not on PATH")
def test_a_chunk_on_the_server_reduces_metrics_and_positions_from_the_true_state() -> None:
    params = EnvParams(team_sizes=(1, 1), episode_length=150)
    rcss_naive, random = bots("rcss_naive", "random")
    chunk = Chunk(pair=(0, 1), first_home=True, index=0, games=2, seed=3)  # two servers
    naive_record, random_record = play_chunk(rcss_naive, random, chunk, params=params,
                                             simulator=RCSS)  # fmt: skip
    np.testing.assert_array_equal(naive_record.goals, random_record.goals[:, ::-1])
    for record in (naive_record, random_record):
        assert record.metrics.shape == (2, len(T.STEP_METRICS))
        # a team of one has no teammate distance; every other metric is a number
        column = T.STEP_METRICS.index(T.TEAMMATE_DISTANCE)
        assert np.isnan(record.metrics[:, column]).all()
        assert np.isfinite(np.delete(record.metrics, column, axis=1)).all()
        assert record.positions.sum() == 2 * 150  # every step of both games, one player
    naive = dict(zip(T.STEP_METRICS, naive_record.metrics.mean(axis=0), strict=True))
    rand = dict(zip(T.STEP_METRICS, random_record.metrics.mean(axis=0), strict=True))
    assert naive[T.MOVE] > 0.5  # the naive team mostly dashes (its commands' equivalents)
    assert abs(rand[T.MOVE]) < 0.2  # random moves average out
    assert naive[T.BALL_DISTANCE] < rand[T.BALL_DISTANCE]  # it chases the ball


def test_a_chunk_with_a_void_game_is_played_again_whole(faulty_games) -> None:
    teams = bots("naive", "random")
    clean = run_tournament(teams, params=SHORT_1V1, games=4, batch=2, seed=1)
    faulty_games(1)  # the first chunk loses a game to a server fault
    result = run_tournament(teams, params=SHORT_1V1, games=4, batch=2, seed=1)
    assert result.voided == 1
    assert clean.voided == 0
    record = result.record("naive", "random")
    assert record.games == 4  # every game counted is a whole one
    assert record.metrics.shape[0] == 4


def test_a_server_that_keeps_failing_gives_no_result(faulty_games) -> None:
    faulty_games(100)
    with pytest.raises(ServerFaultError, match="server faults cut games short in 4 attempts"):
        run_tournament(bots("naive", "random"), params=SHORT_1V1, games=2, batch=2, seed=1)
