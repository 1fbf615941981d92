"""`RolloutWorker`: B games of the batched env, one forward pass per team per step.

    worker = RolloutWorker(ExperimentSpec(env=EnvParams.for_team_size(2)), index=0)
    worker.set_weights(learner.weights(), version=learner.version)
    worker.set_opponent(scheme.sample(), weights=None)      # self-play, a snapshot or a bot
    while True:
        trajectories, metrics = worker.collect()            # one fragment per learning side
        learner.update(trajectories)

Runners build their workers with `RolloutWorker(spec, index)` and collect with
`collect_fragment(worker, league, shaping=...)`: the opponent the league picks, one fragment,
the games' results back to the league. `LocalRunner` passes the league itself; a Ray worker
a client of the league actor.

The learning team plays home in every game (the canonical frames make the sides equivalent).
On the RoboCup server a fixed opponent may be a team the env plays itself (`rcss_naive`, an
external team's `ext=PATH`: `scripted_opponent`); the worker's games are built with it on the
away side, and that opponent's `ScriptedPlayer` only fills the ignored actions.
All games start together and last the same number of steps, so episodes stay aligned: a new
opponent set with `set_opponent` takes over at the next episode start, and LSTM states reset
for all games at once.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import torch

from football_env.observation import OBS_KEYS, obs_shapes
from football_env.params import AWAY, HOME
from football_env.teams import make_team
from football_env.vector_env import VecStep
from league.config import FixedConfig
from league.core import LATEST_ID, GameResult, OpponentChoice, OpponentKind, Weights
from mappo.algorithm.players import BotPlayer, PolicyPlayer, ScriptedPlayer, check_action_size
from mappo.algorithm.trajectory import Trajectory
from mappo.config.simulator import make_vector_env
from mappo.config.spec import ExperimentSpec
from mappo.logs import metrics as M
from mappo.loop.checkpoint import to_arrays, to_tensors
from mappo.networks.policy import NUM_LSTM_LAYERS, Policy
from rcss_bridge.env.config import rcss_script

SELF_PLAY = OpponentChoice(LATEST_ID, OpponentKind.LATEST)


@dataclass
class _Side:
    """One team of the worker's games: who plays it, and whether it learns from them."""

    team: int
    player: PolicyPlayer | BotPlayer | ScriptedPlayer
    learning: bool  # its experience goes into trajectories


class RolloutWorker:
    """Collects fixed-length `Trajectory` fragments with batched team inference."""

    def __init__(self, spec: ExperimentSpec, index: int) -> None:
        """The run's `index`-th worker: `spec`'s env, network, simulator and rollout shape
        (`games_per_worker` games), seed `spec.worker_seed(index)`. A fixed opponent that is a
        server team (`scripted_opponent`) plays the away side of its games."""
        rollout, seed = spec.rollout, spec.worker_seed(index)
        self.env_params = spec.env
        self.num_games = rollout.games_per_worker
        self.fragment_length = rollout.fragment_length
        self.chunk_length = rollout.chunk_length
        self.both_sides = rollout.both_sides
        self.worker_id = index
        self.seed = seed
        self.policy = Policy(spec.network).eval()
        self._opponent_policy = Policy(spec.network).eval()
        self._opponent_key: tuple[str, int | None] | None = None
        self.version = -1
        self._generator = torch.Generator().manual_seed(seed)
        self.scripted_opponent = scripted_opponent(spec)
        self.env = make_vector_env(
            spec.simulator,
            self.num_games,
            spec.env,
            seed=seed,
            scripted=(None, self.scripted_opponent),
        )
        self._on_server = spec.simulator.on_server
        check_action_size(self.policy, self.env.action_space.shape[0])
        self._out: VecStep = self.env.reset(seed=seed)
        self._starts = np.ones(self.num_games, dtype=bool)  # [B] the next step starts an episode
        self._pending: tuple[OpponentChoice, Weights | None] | None = None
        self.opponent = SELF_PLAY
        self._sides = (self._side(HOME, learning=True), self._side(AWAY, learning=self.both_sides))

    # -- configuration -------------------------------------------------------------------

    def set_weights(self, weights: Mapping[str, torch.Tensor], version: int) -> None:
        """Load the learner's policy weights of `version` (used by the learning side)."""
        self.policy.load_state_dict(weights)
        self.version = version

    def set_shaping(self, enabled: bool) -> None:
        """Switch the shaped reward terms (the learner's curriculum decides)."""
        self.env.set_shaping(enabled)

    def set_opponent(self, choice: OpponentChoice, weights: Weights | None = None) -> None:
        """Play `choice` from the next episode start on (`weights` for a WEIGHTS opponent)."""
        if choice.kind is OpponentKind.WEIGHTS and weights is None:
            raise ValueError(f"opponent {choice.opponent_id} needs its weights")
        self._pending = (choice, weights)

    # -- collection ----------------------------------------------------------------------

    def collect(self) -> tuple[list[Trajectory], dict[str, float]]:
        """Play `fragment_length` steps in every game; one trajectory per learning side. The
        env is parked at the end (`VectorEnv.park`) until the next collect steps it."""
        if self.version < 0:
            raise RuntimeError("set_weights() before collect()")
        begin = time.perf_counter()
        faults, missed = self.env.failures, self.env.missed_cycles
        if self._pending is not None and self._starts.all():
            self._apply_opponent(*self._pending)
            self._pending = None
        learners = [side for side in self._sides if side.learning]
        buffers = [self._empty_trajectory(side.team) for side in learners]
        results: list[list[GameResult]] = [[] for _ in learners]
        for t in range(self.fragment_length):
            actions = []
            for side in self._sides:
                k = learners.index(side) if side.learning else -1
                actions.append(self._act(side, t, buffers[k] if k >= 0 else None))
            self._out = self.env.step(actions[HOME], actions[AWAY])
            for buf, res, side in zip(buffers, results, learners, strict=True):
                buf.rewards[t] = self._out.reward[side.team].reshape(-1)
                buf.dones[t] = self._out.done
                buf.truncated[t] = self._out.truncated
                res.extend(self._results(side.team))
            self._starts = self._out.done.copy()
        self.env.park()  # the learner's turn: a server would give up on idle clients in 25 s
        trajectories = []
        for buf, res, side in zip(buffers, results, learners, strict=True):
            for key, value in self._out.global_state[side.team].items():
                buf.global_state[key][-1] = value
            trajectories.append(self._finish(buf, side, tuple(res)))
        elapsed = time.perf_counter() - begin
        steps = self.fragment_length * self.num_games * self.env_params.num_players
        finished = results[0]
        metrics = {
            M.WORKER_SECONDS: elapsed,
            M.WORKER_AGENT_STEPS_PER_S: steps / elapsed,
            M.WORKER_GAMES: float(len(finished)),
        }
        if self._on_server:
            metrics[M.ENV_SERVER_FAULTS] = float(self.env.failures - faults)
            metrics[M.ENV_MISSED_CYCLES] = float(self.env.missed_cycles - missed)
        if finished:
            metrics[M.ENV_GOALS_FOR] = float(np.mean([r.goals_for for r in finished]))
            metrics[M.ENV_GOALS_AGAINST] = float(np.mean([r.goals_against for r in finished]))
        return trajectories, metrics

    def close(self) -> None:
        """Stop the simulator's processes (rcssserver); a football_env worker has none."""
        self.env.close()

    # -- checkpoints ---------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """The games in progress and everything that decides how they go on: the env state,
        the episode-start flags, the sampling generator, each side's LSTM states (or the bot's
        memory), the opponent playing now and its weights. Arrays are tensors, so the state
        goes into a `weights_only` checkpoint. The opponent set for the next episode start
        is not kept: runners set one before every `collect`."""
        weights = (
            self._opponent_policy.state_dict()
            if self.opponent.kind is OpponentKind.WEIGHTS
            else None
        )
        return {
            "env": to_tensors(self.env.state_dict()),
            "starts": torch.from_numpy(self._starts.copy()),
            "generator": self._generator.get_state(),
            "version": self.version,
            "seed": self.seed,  # handcrafted opponents are made from it
            "opponent": self.opponent.to_state(),
            "opponent_weights": weights,
            "sides": [_side_state(side) for side in self._sides],
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Continue exactly where `state_dict` was taken (same env params and sizes). The
        learning side's weights are not part of it: `set_weights` before `collect`."""
        saved_env = to_arrays(state["env"])
        self._out = self.env.load_state_dict(saved_env)
        self._starts = state["starts"].numpy().copy()
        if "state" not in saved_env:  # a simulator that restarts its games (rcssserver)
            self._starts[:] = True
        self._generator.set_state(state["generator"])
        self.version = int(state["version"])
        self.seed = int(state["seed"])
        self._pending = None
        choice = OpponentChoice.from_state(state["opponent"])
        self._opponent_key = None  # so that the saved weights are loaded
        self._apply_opponent(choice, state["opponent_weights"])
        for side, saved in zip(self._sides, state["sides"], strict=True):
            if isinstance(side.player, PolicyPlayer):
                h, c = saved["lstm"]
                side.player.lstm = (h.clone(), c.clone())
            elif isinstance(side.player, BotPlayer):
                side.player.team.load_state_dict(to_arrays(saved["bot"]))

    # -- internals -----------------------------------------------------------------------

    def _side(self, team: int, *, learning: bool, policy: Policy | None = None) -> _Side:
        player = PolicyPlayer(
            policy or self.policy,
            num_games=self.num_games,
            team_size=self.env_params.team_sizes[team],
            generator=self._generator,
        )
        return _Side(team, player, learning)

    def _apply_opponent(self, choice: OpponentChoice, weights: Weights | None) -> None:
        script = rcss_script(choice.team_name or "")
        if choice.kind is OpponentKind.HANDCRAFTED and script is not None:
            if script != self.scripted_opponent:
                raise ValueError(
                    f"opponent {choice.team_name!r} plays in the env: this worker's games "
                    f"were built for {self.scripted_opponent!r}"
                )
            size = self.env_params.team_sizes[AWAY]
            shape = self.env.action_space.shape[0]
            player = ScriptedPlayer(num_games=self.num_games, team_size=size, action_size=shape)
            away = _Side(AWAY, player, learning=False)
        elif choice.kind is OpponentKind.HANDCRAFTED:
            assert choice.team_name is not None
            bot = make_team(choice.team_name, self.env_params, AWAY, seed=self.seed + 1)
            away = _Side(AWAY, BotPlayer(bot), learning=False)
        elif choice.kind is OpponentKind.WEIGHTS:
            key = (choice.opponent_id, choice.version)
            if key != self._opponent_key:
                assert weights is not None
                self._opponent_policy.load_state_dict(weights)
                self._opponent_key = key
            away = self._side(AWAY, learning=False, policy=self._opponent_policy)
        else:
            away = self._side(AWAY, learning=self.both_sides)
        self._sides = (self._sides[HOME], away)
        self.opponent = choice

    def _act(self, side: _Side, t: int, buf: Trajectory | None) -> np.ndarray:
        """Actions `[B, N_team, 2]` of one team for step t, recording them when learning."""
        obs = self._out.obs[side.team]
        if buf is None or not isinstance(side.player, PolicyPlayer):
            return side.player.act(obs, self._starts)
        flat = {key: buf.obs[key][t] for key in OBS_KEYS}  # [M, ...] views of the buffer
        for key in OBS_KEYS:
            flat[key][...] = obs[key].reshape(flat[key].shape)
        for key, value in self._out.global_state[side.team].items():
            buf.global_state[key][t] = value
        buf.starts[t] = self._starts
        if t % self.chunk_length == 0:
            h, c = side.player.lstm
            buf.lstm_states[t // self.chunk_length] = torch.stack([h, c]).numpy()
        actions = side.player.act(obs, self._starts, flat=flat)
        buf.actions[t] = actions.reshape(buf.actions.shape[1:])
        buf.log_probs[t] = side.player.log_prob
        return actions

    def _results(self, team: int) -> list[GameResult]:
        """The games that ended with this step, as `team` saw them; a game cut short (a
        server fault) is void: it counts for no one."""
        done = np.flatnonzero(self._out.done & ~self._out.truncated)
        own, other = (0, 1) if team == HOME else (1, 0)
        return [
            GameResult.from_goals(
                opponent_id=self.opponent.opponent_id,
                goals_for=int(self._out.final_score[b, own]),
                goals_against=int(self._out.final_score[b, other]),
                policy_version=self.version,
            )
            for b in done
        ]

    def _empty_trajectory(self, team: int) -> Trajectory:
        glob = self._out.global_state[team]
        return Trajectory.empty(
            length=self.fragment_length,
            num_games=self.num_games,
            team_size=self.env_params.team_sizes[team],
            obs_shapes=obs_shapes(self.env_params, team),
            global_shapes={k: v.shape[1:] for k, v in glob.items()},
            lstm=(NUM_LSTM_LAYERS, self.policy.config.lstm_size),
            chunk_length=self.chunk_length,
            action_size=self.policy.config.action_size,
        )

    def _finish(self, buf: Trajectory, side: _Side, results: tuple[GameResult, ...]) -> Trajectory:
        """The filled-in fragment, with what describes it as a whole."""
        trajectory = dataclasses.replace(
            buf,
            policy_version=self.version,
            opponent_id=self.opponent.opponent_id,
            results=results,
            mirror=side.team == AWAY,
        )
        trajectory.validate()
        return trajectory


def _side_state(side: _Side) -> dict[str, Any]:
    if isinstance(side.player, PolicyPlayer):
        h, c = side.player.lstm
        return {"lstm": [h.clone(), c.clone()]}
    if isinstance(side.player, BotPlayer):
        return {"bot": to_tensors(side.player.team.state_dict())}
    return {}  # a server team: the env plays it, and restarts its games on resume


def scripted_opponent(spec: ExperimentSpec) -> str | None:
    """The server team (`rcss_script`) a run's fixed opponent is, if it is one."""
    team = getattr(spec.opponent, "team", None)
    return rcss_script(team) if isinstance(spec.opponent, FixedConfig) and team else None


class LeagueClient(Protocol):
    """What a worker asks of the league: who to play, their weights, and how games went."""

    def sample(self) -> OpponentChoice: ...

    def opponent(self, choice: OpponentChoice) -> tuple[OpponentChoice, Weights | None]:
        """`choice` as the worker plays it, with its weights when it is a policy."""
        ...

    def record(self, results: Sequence[GameResult]) -> None: ...


def collect_fragment(
    worker: RolloutWorker, league: LeagueClient, *, shaping: bool
) -> tuple[list[Trajectory], dict[str, float]]:
    """One fragment against an opponent the league picks (from the next episode start, see
    `RolloutWorker.set_opponent`); the home side's results go back to the league. The worker
    holds the learner's weights already (`set_weights`)."""
    worker.set_opponent(*league.opponent(league.sample()))
    worker.set_shaping(shaping)
    trajectories, metrics = worker.collect()
    league.record(trajectories[0].results)
    return trajectories, metrics
