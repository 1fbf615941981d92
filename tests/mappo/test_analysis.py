"""The analysis: team metrics and position counts on hand-worked cases, the tables of a
hand-made tournament result, and the report's files (CSV that parses, PNGs of the stated
size)."""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from football_env.params import FORMATION_11, EnvParams
from mappo.evaluation import team_metrics as T
from mappo.evaluation.analysis import plots, report, tables
from mappo.evaluation.analysis.heatmaps import figure_pixels, plot_positions, spawn_positions
from mappo.evaluation.positions import PositionCounts, grid_shape, position_counts
from mappo.evaluation.tournament import SideRecord, TournamentResult

# -- team metrics ----------------------------------------------------------------------


def test_distances_to_a_point() -> None:
    pos = np.array([[[0.0, 0.0], [3.0, 4.0]], [[1.0, 1.0], [1.0, -1.0]]])  # [2, 2, 2]
    target = np.array([[0.0, 0.0], [1.0, 0.0]])
    # game 0: 0 and 5; game 1: 1 and 1
    np.testing.assert_allclose(T.distances(pos=pos, target=target), [[0.0, 5.0], [1.0, 1.0]])
    np.testing.assert_allclose(T.mean_distance(pos=pos, target=target), [2.5, 1.0])
    np.testing.assert_allclose(T.min_distance(pos=pos, target=target), [0.0, 1.0])


def test_mean_pairwise_distance() -> None:
    # a 3-4-5 triangle: (3 + 4 + 5) / 3 = 4; two players 10 apart: 10
    triangle = np.array([[[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]]])
    np.testing.assert_allclose(T.mean_pairwise_distance(pos=triangle), [4.0])
    pair = np.array([[[0.0, 0.0], [6.0, 8.0]]])
    np.testing.assert_allclose(T.mean_pairwise_distance(pos=pair), [10.0])
    assert np.isnan(T.mean_pairwise_distance(pos=np.zeros((2, 1, 2)))).all()


def test_mean_pairwise_distance_matches_a_loop() -> None:
    pos = np.random.default_rng(0).uniform(-50, 50, (4, 6, 2))
    expected = [
        np.mean([math.dist(g[i], g[j]) for i in range(6) for j in range(i + 1, 6)]) for g in pos
    ]
    np.testing.assert_allclose(T.mean_pairwise_distance(pos=pos), expected)


def test_action_means_clip_like_the_env() -> None:
    actions = np.array([[[0.5, -1.0], [1.5, 0.5]]])  # 1.5 is played as 1
    # move (0.5 + 1) / 2 = 0.75, rotate (-1 + 0.5) / 2 = -0.25, |rotate| (1 + 0.5) / 2 = 0.75
    np.testing.assert_allclose(T.action_means(actions=actions), [[0.75, -0.25, 0.75]])


def test_step_metrics_columns() -> None:
    # two players at (-40, 0) and (-30, 0), ball at (-30, 0), own goal (-50, 0):
    # to the ball 10 and 0 (mean 5, closest 0), 10 apart, nearest to the goal 10 away;
    # actions: moves 1 and 0 (mean 0.5), rotates -0.5 and 0.5 (mean 0, mean |.| 0.5);
    # the ball in the team's own half. A second game: the same with the ball at (20, 0), in
    # the opponents' half (to the ball 60 and 50, closest 50)
    pos = np.array([[[-40.0, 0.0], [-30.0, 0.0]]] * 2)
    values = T.step_metrics(
        pos=pos,
        ball=np.array([[-30.0, 0.0], [20.0, 0.0]]),
        actions=np.array([[[1.0, -0.5], [0.0, 0.5]]] * 2),
        own_goal=np.array([-50.0, 0.0]),
    )
    assert values.shape == (2, len(T.STEP_METRICS))
    expected = {
        T.MOVE: 0.5,
        T.ROTATE: 0.0,
        T.ABS_ROTATE: 0.5,
        T.BALL_DISTANCE: 5.0,
        T.TEAMMATE_DISTANCE: 10.0,
        T.CLOSEST_TO_BALL: 0.0,
        T.CLOSEST_TO_OWN_GOAL: 10.0,
        T.BALL_FORWARD: 0.0,
    }
    np.testing.assert_allclose(values[0], [expected[m] for m in T.STEP_METRICS])
    forward = {**expected, T.BALL_DISTANCE: 55.0, T.CLOSEST_TO_BALL: 50.0, T.BALL_FORWARD: 1.0}
    np.testing.assert_allclose(values[1], [forward[m] for m in T.STEP_METRICS])


def test_metric_sums_average_over_steps() -> None:
    sums = T.MetricSums(2)
    assert np.isnan(sums.game_means()).all()
    k = len(T.STEP_METRICS)
    sums.add(np.full((2, k), 1.0))
    sums.add(np.array([np.full(k, 3.0), np.full(k, 5.0)]))
    # game 0: (1 + 3) / 2 = 2; game 1: (1 + 5) / 2 = 3
    np.testing.assert_allclose(sums.game_means(), [np.full(k, 2.0), np.full(k, 3.0)])


def test_estimate() -> None:
    # 1, 0.5, 0.5, 1: mean 0.75, sample std sqrt(4 * 0.0625 / 3) = 0.288675, s.e. 0.144338
    e = T.estimate(np.array([1.0, 0.5, 0.5, 1.0]))
    assert (e.mean, e.games) == (0.75, 4)
    assert e.stderr == pytest.approx(0.144338, abs=1e-6)
    assert e.ci95 == pytest.approx((0.75 - 1.96 * 0.144338, 0.75 + 1.96 * 0.144338), abs=1e-5)
    one = T.estimate(np.array([2.0]))
    assert (one.mean, one.games) == (2.0, 1)
    assert math.isnan(one.stderr)
    assert T.estimate(np.array([])).games == 0


# -- position counts -------------------------------------------------------------------


def test_position_counts_cells() -> None:
    params = EnvParams.for_team_size(2)
    assert grid_shape(params) == (50, 35)  # 2 x 2 cells on the 100 x 70 pitch
    # game 0: shirt 0 in the corner (-50, -35) -> cell (0, 0); shirt 1 at (0, 0) ->
    #   ((0 + 50) / 100 * 50, (0 + 35) / 70 * 35) = (25, 17.5) -> (25, 17)
    # game 1: shirt 0 at (49.9, 34.9) -> (49, 34); shirt 1 on the far corner (50, 35) is
    #   clipped into the last cell (49, 34)
    pos = np.array([[[-50.0, -35.0], [0.0, 0.0]], [[49.9, 34.9], [50.0, 35.0]]])
    counts = position_counts(pos=pos, half_length=50.0, half_width=35.0, shape=(50, 35))
    assert counts.shape == (2, 50, 35)
    assert counts.sum() == 4
    assert counts[0, 0, 0] == 1
    assert counts[0, 49, 34] == 1
    assert counts[1, 25, 17] == 1
    assert counts[1, 49, 34] == 1
    total = PositionCounts(team_size=2, params=params)
    total.add(pos)
    total.add(pos)
    np.testing.assert_array_equal(total.counts, 2 * counts)


def test_spawn_positions() -> None:
    np.testing.assert_array_equal(spawn_positions(EnvParams(), 11), FORMATION_11)
    assert spawn_positions(EnvParams(spawn="random"), 11) is None
    assert spawn_positions(EnvParams.for_team_size(5), 5) is None


def test_position_figure_has_the_stated_size(tmp_path: Path) -> None:
    params = EnvParams()
    counts = np.random.default_rng(0).integers(0, 5, (11, *grid_shape(params)))
    path = plot_positions(
        counts, params=params, title="t", path=tmp_path / "p.png", spawn=FORMATION_11
    )
    assert figure_pixels(11) == (1200, 795)  # 4 panels of 3 in x 3 rows of 2.4 in + 0.75 in
    with Image.open(path) as image:
        assert image.size == figure_pixels(11)
    small = plot_positions(counts[:2], params=params, title="t", path=tmp_path / "q.png")
    with Image.open(small) as image:
        assert image.size == figure_pixels(2) == (600, 315)


# -- tables of a hand-made tournament --------------------------------------------------

# goals (first team, second team) per game, and the first team's outcomes:
#   a-b: 2-1, 0-0, 1-3 -> 1, 0.5, 0: mean 0.5, s.e. 0.5 / sqrt(3) = 0.288675
#   a-c: 1-0, 1-0      -> 1, 1:       mean 1,   s.e. 0
#   b-c: 0-0, 0-1, 2-0, 0-0 -> 0.5, 0, 1, 0.5: mean 0.5, sample std sqrt(0.5 / 3) = 0.408248,
#        s.e. 0.204124
GOALS = {
    ("a", "b"): [[2, 1], [0, 0], [1, 3]],
    ("a", "c"): [[1, 0], [1, 0]],
    ("b", "c"): [[0, 0], [0, 1], [2, 0], [0, 0]],
}
PARAMS = EnvParams.for_team_size(1)


def record(goals: np.ndarray, offset: float) -> SideRecord:
    """Metrics: column k of game g is offset + k + g."""
    g, k = len(goals), len(T.STEP_METRICS)
    metrics = offset + np.arange(k)[None, :] + np.arange(g)[:, None]
    positions = np.zeros((1, *grid_shape(PARAMS)), dtype=np.int64)
    positions[0, 10, 10] = g
    return SideRecord(goals=np.array(goals), metrics=metrics.astype(float), positions=positions)


def hand_made() -> TournamentResult:
    records = {}
    for (first, second), goals in GOALS.items():
        records[first, second] = record(np.array(goals), offset=0.0)
        records[second, first] = record(np.array(goals)[:, ::-1], offset=100.0)
    return TournamentResult(labels=("a", "b", "c"), params=PARAMS, records=records)


def test_outcome_matrix() -> None:
    mean, stderr, games = tables.outcome_matrix(hand_made())
    nan = float("nan")
    np.testing.assert_allclose(
        mean, [[nan, 0.5, 1.0], [0.5, nan, 0.5], [0.0, 0.5, nan]], equal_nan=True
    )
    np.testing.assert_allclose(mean + mean.T, np.where(np.eye(3), nan, 1.0), equal_nan=True)
    assert stderr[0, 1] == pytest.approx(0.288675, abs=1e-6)
    assert stderr[1, 2] == pytest.approx(0.204124, abs=1e-6)
    assert stderr[0, 2] == 0.0
    assert games.tolist() == [[0, 3, 2], [3, 0, 4], [2, 4, 0]]


def test_wdl_rows() -> None:
    assert tables.wdl_rows(hand_made()) == [
        ["a", "b", 3, 1, 1, 1],
        ["a", "c", 2, 2, 0, 0],
        ["b", "a", 3, 1, 1, 1],
        ["b", "c", 4, 1, 2, 1],
        ["c", "a", 2, 0, 0, 2],
        ["c", "b", 4, 1, 2, 1],
    ]


def test_metric_rows() -> None:
    rows = tables.metric_rows(hand_made(), opponent="b")
    assert [row[:3] for row in rows] == [["a", "b", 3], ["c", "b", 4]]
    a = dict(zip(tables.METRIC_COLUMNS, rows[0], strict=True))
    assert a[T.OUTCOME] == 0.5
    assert a[T.OUTCOME + "_stderr"] == pytest.approx(0.288675, abs=1e-6)
    assert a[T.GOALS_FOR] == 1.0  # (2 + 0 + 1) / 3
    assert a[T.GOALS_AGAINST] == 4 / 3  # (1 + 0 + 3) / 3
    # move is metric column 0: games 0, 1, 2 -> mean 1, s.e. 1 / sqrt(3)
    assert a[T.MOVE] == 1.0
    assert a[T.MOVE + "_stderr"] == pytest.approx(1 / math.sqrt(3))
    # c against b: the second side's metrics, offset 100; column 3 = ball distance: 103 + g
    c = dict(zip(tables.METRIC_COLUMNS, rows[1], strict=True))
    assert c[T.BALL_DISTANCE] == 103 + 1.5
    assert len(tables.metric_rows(hand_made())) == 6


def test_markdown_tables() -> None:
    outcomes = tables.outcomes_markdown(hand_made())
    assert "| a | — | 0.500 ± 0.289 | 1.000 ± 0.000 | 0.750 |" in outcomes
    assert "| c | 0.000 ± 0.000 | 0.500 ± 0.204 | — | 0.250 |" in outcomes
    assert "over 2 / 3 / 4 games per pairing" in outcomes  # the distinct game counts
    metrics = tables.team_metrics_markdown(hand_made(), reference="b")
    assert "| metric (against b) | a | c |" in metrics
    assert "| outcome | 0.500 ± 0.289 | 0.500 ± 0.204 |" in metrics
    assert "(3 / 4 games against b)" in metrics
    assert "(own goal at x = -50)" in metrics
    assert "distances are pitch units (the pitch is 100 x 70)" in metrics
    server = dataclasses.replace(hand_made(), params=EnvParams.rcss(2))
    metrics = tables.team_metrics_markdown(server, reference="b")
    assert "(own goal at x = -52.5)" in metrics
    assert "distances are metres (the pitch is 105 x 68)" in metrics


def test_format_estimate() -> None:
    assert tables.format_estimate(T.Estimate(0.88, 0.0123, 5), 3) == "0.880 ± 0.012"
    assert tables.format_estimate(T.Estimate(0.88, float("nan"), 1), 2) == "0.88"
    assert tables.format_estimate(T.Estimate(float("nan"), float("nan"), 3), 2) == tables.EMPTY


# -- the report ------------------------------------------------------------------------


def read_csv(path: Path) -> list[list[str]]:
    with path.open(newline="") as f:
        return list(csv.reader(f))


def test_report_files(tmp_path: Path) -> None:
    files = report.write_report(hand_made(), tmp_path / "out", reference="b")
    out = tmp_path / "out"
    expected = {
        report.OUTCOMES_CSV,
        report.OUTCOMES_STDERR_CSV,
        report.OUTCOMES_MD,
        report.OUTCOMES_PNG,
        report.WDL_CSV,
        report.WDL_PNG,
        report.TEAM_METRICS_CSV,
        report.TEAM_METRICS_MD,
        report.METRICS_CSV,
        "positions_a.png",
        "positions_b.png",
        "positions_c.png",
    }
    assert set(files) == expected
    assert {p.name for p in out.iterdir()} == expected
    assert read_csv(out / report.OUTCOMES_CSV) == [
        ["", "a", "b", "c"],
        ["a", "", "0.5", "1.0"],
        ["b", "0.5", "", "0.5"],
        ["c", "0.0", "0.5", ""],
    ]
    stderr = read_csv(out / report.OUTCOMES_STDERR_CSV)
    assert float(stderr[1][2]) == pytest.approx(0.288675, abs=1e-6)
    wdl = read_csv(out / report.WDL_CSV)
    assert wdl[0] == list(tables.WDL_COLUMNS)
    assert all(int(r[3]) + int(r[4]) + int(r[5]) == int(r[2]) for r in wdl[1:])
    metrics = read_csv(out / report.TEAM_METRICS_CSV)
    assert metrics[0] == list(tables.METRIC_COLUMNS)
    assert [r[:2] for r in metrics[1:]] == [["a", "b"], ["c", "b"]]
    assert len(read_csv(out / report.METRICS_CSV)) == 1 + 6
    for name, size in (
        (report.OUTCOMES_PNG, plots.matrix_pixels(3)),
        (report.WDL_PNG, plots.wdl_pixels(3)),
        ("positions_a.png", figure_pixels(1)),
    ):
        with Image.open(out / name) as image:
            assert image.format == "PNG"
            assert image.size == size


def test_file_slugs() -> None:
    assert report.file_slugs(["naive", "league@3", "a b", "a_b", "..."]) == {
        "naive": "naive",
        "league@3": "league_3",
        "a b": "a_b",
        "a_b": "a_b_3",
        "...": "team",
    }
