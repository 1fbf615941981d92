"""`LocalRunner`: a tiny 1v1 run writes checkpoints, evaluates on schedule and resumes."""

from __future__ import annotations

import logging
import shutil
from dataclasses import asdict
from pathlib import Path

import pytest
import torch

from football_env.params import EnvParams
from league import FixedConfig, SelfPlayConfig, handcrafted_id
from league.core import METRIC_GAMES_TOTAL, metric_games
from mappo.config.learning import NetworkConfig, PPOConfig
from mappo.config.spec import ExperimentSpec, RolloutConfig, RunConfig
from mappo.evaluation.games import evaluate
from mappo.logs import metrics as M
from mappo.loop.checkpoint import (
    checkpoint_name,
    list_checkpoints,
    load_policy,
    save_checkpoint,
    with_config,
)
from mappo.loop.local import LocalRunner, load_worker_states
from mappo.loop.schedule import CLOCK_KEY, Budget, Hooks, RunClock, run_progress
from mappo.networks.policy import Policy

NET = NetworkConfig(hidden_size=32, embed_size=16, num_heads=2, lstm_size=16)
BOT = handcrafted_id("random")


def make_spec(ppo: PPOConfig | None = None, **overrides) -> ExperimentSpec:
    """1v1 against `random`, 2 games of 50 steps per iteration, evaluation every 2nd;
    `overrides` are fields of `RolloutConfig` or `RunConfig`."""
    rollout = {"games_per_worker": 2, "fragment_length": 50, "chunk_length": 25}
    run = {
        "eval_every": 2,
        "eval_games": 2,
        "eval_opponents": ("random",),
        "checkpoint_every": 1,
        "keep_checkpoints": 2,
    }
    for key, value in overrides.items():
        (rollout if key in RolloutConfig.__dataclass_fields__ else run)[key] = value
    return ExperimentSpec(
        env=EnvParams.for_team_size(1).replace(episode_length=50),
        network=NET,
        ppo=ppo or PPOConfig(epochs=2),
        opponent=FixedConfig(team="random"),
        rollout=RolloutConfig(**rollout),
        run=RunConfig(**run),
        seed=0,
    )


def make_runner(
    out_dir: Path | None,
    device: str = "cpu",
    clock: RunClock | None = None,
    ppo: PPOConfig | None = None,
    **overrides,
) -> LocalRunner:
    return LocalRunner(make_spec(ppo, **overrides), out_dir=out_dir, device=device, clock=clock)


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[LocalRunner, list[dict[str, float]], Path]:
    out = tmp_path_factory.mktemp("run")
    runner = make_runner(out)
    history = runner.run(iterations=2)
    return runner, history, out


def test_two_iterations_write_checkpoints(trained) -> None:
    runner, history, out = trained
    assert len(history) == 2
    assert runner.learner.version == 2
    assert runner.checkpoints.checkpoint_dir == out / "checkpoints"
    assert list_checkpoints(out / "checkpoints") == [
        out / "checkpoints" / checkpoint_name(1),
        out / "checkpoints" / checkpoint_name(2),
    ]
    assert M.ENV_MISSED_CYCLES not in history[0]  # server counts only on the server
    for iteration, metrics in enumerate(history, start=1):
        assert metrics[M.ITERATION] == float(iteration)
        assert metrics[M.AGENT_STEPS] == 100.0 * iteration  # 2 games x 1 player x 50 steps
        assert 0.0 <= metrics[M.LEARNER_BUSY] <= 1.0
        assert metrics[M.AGENT_STEPS_PER_S] > 0.0


def test_evaluation_runs_on_its_schedule(trained) -> None:
    _, history, _ = trained
    score = M.eval_metric("random", "score")
    assert score not in history[0]  # iteration 1: 1 % 2 != 0
    assert 0.0 <= history[1][score] <= 1.0
    for stat in ("win", "draw", "loss"):
        assert M.eval_metric("random", stat) in history[1]
    fractions = sum(history[1][M.eval_metric("random", s)] for s in ("win", "draw", "loss"))
    assert fractions == pytest.approx(1.0)


def test_a_checkpoint_team_is_an_evaluation_opponent(trained, tmp_path: Path) -> None:
    """`label=checkpoint` in `eval_opponents` (the team an `init_from` run started from)
    plays like a bot: its games under its label, in every evaluation."""
    learner_state = {"learner": trained[0].learner.state_dict()}
    out = tmp_path / "start"  # a run folder as mappo.train writes it
    save_checkpoint(out / "checkpoints", 2, with_config(learner_state, {"network": asdict(NET)}))
    runner = make_runner(None, eval_opponents=("random", f"start={out}"))
    assert [team.label for team in runner.eval_opponents] == ["random", "start"]
    assert not isinstance(runner.eval_opponents[1].who, str)  # the checkpoint's policy
    metrics = runner.evaluate_now(games=3)
    for label in ("random", "start"):
        win, draw, loss = (metrics[M.eval_metric(label, k)] for k in ("win", "draw", "loss"))
        assert win + draw + loss == pytest.approx(1.0)
    # the games are those of the learner's policy against the checkpoint's, seeded alike
    policy = Policy(NET)
    policy.load_state_dict(runner.learner.weights())
    direct = evaluate(
        policy, load_policy(out / "checkpoints").policy, games=3, params=runner.spec.env, seed=0
    )
    assert metrics == {**metrics, **direct.as_metrics("start")}


def test_league_records_the_games_of_every_iteration(trained) -> None:
    runner, history, _ = trained
    # every 50-step fragment ends both games: 2 games per iteration against the bot
    assert runner.league.games_played() == {BOT: 4}
    assert history[1][METRIC_GAMES_TOTAL] == 4.0
    assert history[1][metric_games(BOT)] == 4.0
    assert history[1][M.EPISODES] == 4.0


def test_resume_continues_with_the_same_state(trained, tmp_path: Path) -> None:
    runner, _, out = trained
    shutil.copytree(out / "checkpoints", tmp_path / "checkpoints")
    fresh = make_runner(tmp_path)
    assert fresh.learner.version == 0
    fresh.resume(tmp_path / "checkpoints")  # the newest file in the directory
    assert fresh.learner.version == runner.learner.version == 2
    assert fresh.learner.agent_steps == runner.learner.agent_steps
    assert fresh.learner.episodes == runner.learner.episodes
    assert fresh.league.state_dict() == runner.league.state_dict()
    assert fresh.league.games_played() == runner.league.games_played()
    assert torch.equal(fresh.learner.generator.get_state(), runner.learner.generator.get_state())
    for key, value in runner.learner.policy.state_dict().items():
        assert torch.equal(fresh.learner.policy.state_dict()[key], value), key
    # `run` counts to a total: one more iteration to reach 3
    history = fresh.run(iterations=3)
    assert len(history) == 1
    assert history[0][M.ITERATION] == 3.0
    assert fresh.league.games_played() == {BOT: 6}
    assert [p.name for p in list_checkpoints(tmp_path / "checkpoints")] == [
        checkpoint_name(2),
        checkpoint_name(3),
    ]


def test_resume_from_a_file(trained, tmp_path: Path) -> None:
    _, _, out = trained
    fresh = make_runner(tmp_path)
    fresh.resume(out / "checkpoints" / checkpoint_name(1))
    assert fresh.learner.version == 1
    assert fresh.league.games_played() == {BOT: 2}


def test_hooks_see_every_row_and_update_and_no_out_dir_writes_nothing(tmp_path: Path) -> None:
    logged: list[tuple[dict[str, float], int]] = []
    updates: list[tuple[int, dict[str, torch.Tensor]]] = []
    spec = ExperimentSpec(
        env=EnvParams.for_team_size(1).replace(episode_length=25),
        network=NET,
        ppo=PPOConfig(epochs=1),
        opponent=SelfPlayConfig(),
        rollout=RolloutConfig(
            games_per_worker=2, fragment_length=25, chunk_length=25, both_sides=True
        ),
        run=RunConfig(eval_every=0, checkpoint_every=1),
    )
    runner = LocalRunner(
        spec,
        out_dir=None,
        device="cpu",
        hooks=Hooks(
            row=lambda metrics, step: logged.append((metrics, step)),
            update=lambda iteration, weights: updates.append((iteration, weights())),
        ),
    )
    assert runner.save() is None
    history = runner.run(iterations=2)
    assert [step for _, step in logged] == [1, 2]
    assert [m for m, _ in logged] == history
    # after each update, that update's policy (the second differs from the first)
    assert [iteration for iteration, _ in updates] == [1, 2]
    first, second = (weights for _, weights in updates)
    assert first.keys() == runner.learner.weights().keys()
    assert any(not torch.equal(first[k], second[k]) for k in first)
    assert all(torch.equal(second[k], v) for k, v in runner.learner.weights().items())
    # both sides learn: 2 trajectories of 2 games x 25 steps per iteration
    assert history[1][M.AGENT_STEPS] == 200.0
    # no evaluations on the schedule (eval_every=0); the last row has the final one
    assert not any(key.startswith("eval/") for key in history[0])
    assert history[1][M.EVAL_ITERATION] == 2.0
    assert list(tmp_path.iterdir()) == []


def test_rollout_config_validation() -> None:
    with pytest.raises(ValueError, match="multiple of"):
        RolloutConfig(fragment_length=50, chunk_length=20)
    with pytest.raises(ValueError, match="games_per_worker"):
        RolloutConfig(games_per_worker=0)
    with pytest.raises(ValueError, match="num_workers"):
        RolloutConfig(num_workers=True)


def test_a_spec_learns_from_both_sides_only_with_equal_teams() -> None:
    with pytest.raises(ValueError, match="both_sides needs equal team sizes, got 2v1"):
        ExperimentSpec(env=EnvParams(team_sizes=(2, 1)), rollout=RolloutConfig(both_sides=True))


def test_worker_seeds_come_from_the_run_seed() -> None:
    spec = ExperimentSpec(env=EnvParams.for_team_size(1), seed=3)
    assert [spec.worker_seed(i) for i in range(3)] == [3000, 3001, 3002]
    runner = LocalRunner(
        ExperimentSpec(
            env=EnvParams.for_team_size(1),
            network=NET,
            rollout=RolloutConfig(num_workers=2, games_per_worker=1, fragment_length=25),
            seed=3,
        )
    )
    assert [(w.worker_id, w.seed) for w in runner.workers] == [(0, 3000), (1, 3001)]


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_evaluation_leaves_a_cuda_learner_on_its_device(tmp_path: Path) -> None:
    runner = make_runner(tmp_path, device="cuda", eval_every=1)
    runner.run(iterations=2)
    assert next(runner.learner.policy.parameters()).device.type == "cuda"


def test_a_resumed_run_is_the_run_that_never_stopped(tmp_path: Path) -> None:
    """Two iterations, a checkpoint, a new runner resumed from it and one more iteration:
    the same weights, counters and league as three iterations straight. Fragments of 25
    steps in 50-step episodes, so the checkpoint falls in the middle of the games."""
    straight = make_runner(None, fragment_length=25, eval_every=0)
    straight.run(iterations=3)
    first = make_runner(tmp_path, fragment_length=25, eval_every=0)
    first.run(iterations=2)
    resumed = make_runner(None, fragment_length=25, eval_every=0)
    resumed.resume(tmp_path / "checkpoints")
    resumed.run(iterations=3)
    for key, value in straight.learner.policy.state_dict().items():
        assert torch.equal(resumed.learner.policy.state_dict()[key], value), key
    for key, value in straight.learner.critic.state_dict().items():
        assert torch.equal(resumed.learner.critic.state_dict()[key], value), key
    assert resumed.learner.agent_steps == straight.learner.agent_steps
    assert resumed.league.state_dict() == straight.league.state_dict()


def test_worker_states_load_only_where_the_checkpoint_has_one_per_worker(caplog) -> None:
    loaded: list[tuple[str, object]] = []

    def load(worker: str, state: object) -> None:
        loaded.append((worker, state))

    load_worker_states(["a", "b"], [{"t": 1}, None], load=load)
    assert loaded == [("a", {"t": 1})]  # a worker with no state keeps its fresh games
    loaded.clear()
    with caplog.at_level(logging.WARNING):
        load_worker_states(["a", "b"], [{"t": 1}], load=load)
        load_worker_states(["a", "b"], None, load=load)
    assert loaded == []
    assert [r.getMessage() for r in caplog.records] == [
        "the checkpoint has 1 worker states for 2 workers: the workers start new games",
        "the checkpoint has no worker states for 2 workers: the workers start new games",
    ]


def test_a_budget_holds_what_the_slowest_of_the_last_steps_says_fits() -> None:
    now = [100.0]
    clock = RunClock(now=lambda: now[0])
    budget = Budget(1.0, clock.seconds, memory=2)
    assert budget.holds("update", "evaluation")  # nothing measured yet: 0 s each
    for seconds in (20.0, 5.0):
        budget.record("update", seconds)
    budget.record("evaluation", 10.0)
    assert budget.estimate("update") == 20.0  # the slowest of the last two
    now[0] += 30.0  # 30 + 20 + 10 = 60: just fits
    assert budget.holds("update", "evaluation")
    now[0] += 0.5
    assert not budget.holds("update", "evaluation")
    assert budget.holds("update")
    budget.record("update", 1.0)
    budget.record("update", 1.0)  # the 20 s update has left the memory
    assert budget.holds("update", "evaluation")
    assert Budget(None, lambda: 1e9).holds("update")


def test_a_run_clock_goes_on_from_a_saved_count() -> None:
    now = [5.0]
    clock = RunClock(now=lambda: now[0])
    now[0] += 2.0
    assert clock.seconds() == 2.0
    clock.set(600.0)  # a resumed run: 10 minutes ran before
    now[0] += 1.5
    assert clock.seconds() == 601.5


def test_a_resumed_run_spends_only_what_is_left_of_its_budget(tmp_path: Path) -> None:
    """The checkpoint holds the run's clock: resumed with a budget it has spent already,
    the run makes no update; with a larger budget it goes on."""
    now = [0.0]
    first = make_runner(tmp_path, clock=RunClock(now=lambda: now[0]), eval_every=0)
    first.run(iterations=1)
    now[0] += 120.0  # the iteration "took" two minutes: the checkpoint was written after it
    first.save()
    assert torch.load(  # weights_only: a plain float
        sorted((tmp_path / "checkpoints").iterdir())[-1], weights_only=True
    )[CLOCK_KEY] == pytest.approx(120.0)
    spent = make_runner(None, max_minutes=2.0, eval_every=0)
    spent.resume(tmp_path / "checkpoints")
    assert spent.clock.seconds() >= 120.0
    assert spent.run(iterations=5) == []
    assert spent.version == 1
    assert spent.final_evaluation is not None
    more = make_runner(None, max_minutes=60.0, eval_every=0)
    more.resume(tmp_path / "checkpoints")
    assert len(more.run(iterations=2)) == 1


class SlowRunner(LocalRunner):
    """Each update takes `update_s` and each evaluation `eval_s` on a fake run clock."""

    def __init__(self, update_s: float, eval_s: float, **overrides) -> None:
        self.now = [0.0]
        super().__init__(make_spec(**overrides), clock=RunClock(now=lambda: self.now[0]))
        self.update_s, self.eval_s = update_s, eval_s
        self.evaluated_at: list[int] = []

    def _update(self, progress: float) -> dict[str, float]:
        self.now[0] += self.update_s
        return super()._update(progress)

    def _start_evaluation(self, games: int) -> None:
        self.now[0] += self.eval_s
        self.evaluated_at.append(self.version)
        super()._start_evaluation(games)


def test_no_update_starts_that_the_budget_cannot_hold_with_the_final_evaluation() -> None:
    """A 2-minute budget, updates of 25 s, evaluations of 10 s every 2nd update: after
    update 3 (75 s, evaluated at 2: 85 s) another update and the final evaluation would end
    at 120 s, which fits; after update 4 (120 s, its final evaluation) nothing more."""
    runner = SlowRunner(25.0, 10.0, max_minutes=2.0, eval_every=2, checkpoint_every=0)
    history = runner.run(iterations=50)
    assert runner.version == 4
    assert runner.evaluated_at == [2, 4]  # the final evaluation is the schedule's at 4
    assert runner.clock.seconds() == 120.0
    assert runner.final_evaluation is not None
    assert runner.final_evaluation.iteration == 4
    assert [row.get(M.EVAL_ITERATION) for row in history] == [None, 2.0, None, 4.0]


def test_an_evaluation_the_budget_cannot_hold_is_skipped_and_the_last_update_evaluated() -> None:
    """Evaluations of 40 s, every update due: the one at update 1 runs (nothing measured
    yet), later ones would leave no room for the next update and the final evaluation;
    the run ends with the final evaluation of its last update."""
    runner = SlowRunner(10.0, 40.0, max_minutes=2.0, eval_every=1, checkpoint_every=0)
    runner.run(iterations=50)
    assert runner.evaluated_at[0] == 1
    assert runner.evaluated_at[-1] == runner.version
    assert runner.clock.seconds() <= 120.0
    assert len(runner.evaluated_at) < runner.version


def test_the_final_evaluation_is_not_repeated() -> None:
    runner = SlowRunner(1.0, 1.0, eval_every=3, checkpoint_every=0)
    history = runner.run(iterations=3)
    assert runner.evaluated_at == [3]
    assert history[-1][M.EVAL_ITERATION] == 3.0
    again = runner.run(iterations=3)  # nothing to do: the evaluation of update 3 stands
    assert again == []
    assert runner.evaluated_at == [3]
    assert runner.final_evaluation is not None
    assert runner.final_evaluation.iteration == 3


@pytest.mark.parametrize(
    ("answers", "version"),
    [
        ([False, False, True], 1),  # asked before update 2: update 1 is saved
        ([False, False, False, True], 2),  # asked as update 2 ends: it is saved
    ],
)
def test_a_stop_saves_the_last_update_and_skips_the_final_evaluation(
    tmp_path: Path, answers: list[bool], version: int
) -> None:
    """`stop()` is asked before each update and as it ends."""
    runner = make_runner(tmp_path, eval_every=0, checkpoint_every=0)
    asked = iter(answers)
    history = runner.run(iterations=10, stop=lambda: next(asked))
    assert runner.stopped
    assert runner.version == version
    assert [p.name for p in list_checkpoints(tmp_path / "checkpoints")] == [
        checkpoint_name(version)
    ]
    assert runner.final_evaluation is None
    assert not any(key.startswith("eval/") for row in history for key in row)


def test_run_progress_is_the_further_of_updates_and_wall_clock() -> None:
    assert run_progress(50, 100, 600.0, 60.0) == 0.5  # half the updates, a sixth of the hour
    assert run_progress(10, 100, 1800.0, 60.0) == 0.5  # half the hour, a tenth of the updates
    assert run_progress(10, None, 0.0, None) == 0.0  # no bound: the schedule stays at its start
    assert run_progress(120, 100, 0.0, None) == 1.0  # never past the end


LINEAR = PPOConfig(epochs=1, lr=1e-3, lr_schedule="linear", lr_end_factor=0.2)


def test_a_linear_schedule_lowers_the_step_size_by_updates() -> None:
    """Update k (k - 1 done of 4) steps with lr * (1 - (k - 1) / 4 * (1 - 0.2))."""
    runner = make_runner(None, ppo=LINEAR, eval_every=0, checkpoint_every=0)
    history = runner.run(iterations=4)
    assert [m[M.LEARNING_RATE] for m in history] == pytest.approx([1e-3, 8e-4, 6e-4, 4e-4])
    for optimizer in (runner.learner.policy_opt, runner.learner.critic_opt):
        assert optimizer.param_groups[0]["lr"] == pytest.approx(4e-4)


def test_a_linear_schedule_follows_the_wall_clock_budget_across_a_resume(tmp_path: Path) -> None:
    """With a 10-minute budget and many updates to go the clock sets the step size, and a
    resumed run goes on from its checkpoint's clock, not from the start of the schedule."""
    now = [0.0]
    clock = RunClock(now=lambda: now[0])
    first = make_runner(tmp_path, clock=clock, ppo=LINEAR, max_minutes=10.0, eval_every=0)
    now[0] += 300.0  # half the budget spent before the first update
    (metrics,) = first.run(iterations=1)
    assert metrics[M.LEARNING_RATE] == pytest.approx(1e-3 * (1 - 0.5 * 0.8))
    now[0] += 150.0
    first.save()  # the clock at 450 s
    resumed = make_runner(None, ppo=LINEAR, max_minutes=10.0, eval_every=0)
    resumed.clock = RunClock(now=lambda: now[0])
    resumed.resume(tmp_path / "checkpoints")
    (metrics,) = resumed.run(iterations=2)
    assert metrics[M.LEARNING_RATE] == pytest.approx(1e-3 * (1 - 0.75 * 0.8))


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [("lr_schedule", "cosine", "lr_schedule"), ("lr_end_factor", 1.5, "lr_end_factor")],
)
def test_a_bad_schedule_is_one_error(field: str, value: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        PPOConfig(**{field: value})


@pytest.mark.parametrize("minutes", [0.0, -1.0])
def test_a_budget_must_be_positive(minutes: float) -> None:
    with pytest.raises(ValueError, match="max_minutes"):
        RunConfig(max_minutes=minutes)
