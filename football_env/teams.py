"""Handcrafted teams: fixed opponents for evaluation and the first rungs of a league.

A team maps its observation dict (`[B, N_team, ...]` arrays, see `football_env.observation`)
to actions `[B, N_team, 2]`, vectorised over games and players. Bots read observations
only, never the true state, so they also run on the RoboCup server bridge, which fills the
same keys; the canonical frame (the team attacks +x) lets one bot play either side.

| name       | players do                                                                   |
|------------|------------------------------------------------------------------------------|
| `random`   | uniform `[move, rotate]` in [-1, 1]² from a seeded generator                 |
| `naive`    | each player chases the ball it sees: it runs round the ball to a spot behind |
|            | it on the goal-ball line, faces the opponents' goal and runs through the     |
|            | ball, so that its legs kick it goalwards; it holds back moves that would     |
|            | kick the ball far off its aim. A ball out of sight is remembered for a few   |
|            | steps, then the player turns on the spot to look for it                      |
| `teamwork` | players share what they see. `defender_count(n) = n // 2` of them (the first |
|            | shirts; shirt 0 keeps goal when there are three or more) hold a semicircle   |
|            | before their own goal, turned to face a ball in their half, and clear a ball |
|            | that comes within `clear_distance` of their spot forwards and out to the     |
|            | nearer sideline; the others attack like `naive`. A team of one is `naive`    |
| `chaser`   | each player turns to the ball it sees and runs straight at it, the rule of   |
|            | the server's `rcss_naive`: with `physics="rcss"`, `kick_aim="goal"` its      |
|            | kicks go at the goal as rcss_naive's do (not one of the paper's three bots)  |

    team = make_team("teamwork", params, AWAY, seed=0)
    out = env.reset()
    while True:
        out = env.step(home_policy(out.obs[HOME]), team.act(out.obs[AWAY]))

A bot object plays one batch of games (its memory is `[B, N_team]`); `reset()` clears it.
The bots' pure geometry (steering, ball prediction, approach point, kick guard, defender
spots) lives in `football_env.steering`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import KW_ONLY, dataclass, fields, replace
from typing import Any, Final, Protocol

import numpy as np

from football_env.observation import BALL, SELF, Observation
from football_env.params import BALL_SPEED_SCALE, LENGTH_SCALE, WIDTH_SCALE, EnvParams
from football_env.steering import (
    approach_point,
    defender_count,
    defender_spots,
    ego_to_world,
    kick_guard,
    norm,
    predict_ball,
    steer,
    turn_towards,
    unit,
    world_to_ego,
)

RANDOM: Final = "random"
NAIVE: Final = "naive"
TEAMWORK: Final = "teamwork"
CHASER: Final = "chaser"

ACTION_DTYPE = np.float32


class Team(Protocol):
    """A controller of one team in a batch of B games."""

    def act(self, obs: Observation) -> np.ndarray:
        """Actions `[B, N_team, 2]` (`[move, rotate]` in [-1, 1]) for `obs` `[B, N_team, ...]`."""
        ...

    def reset(self) -> None:
        """Forget any memory (call it when the games start afresh)."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """What the team remembers between steps (numbers, arrays, containers)."""
        ...

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Continue from a `state_dict` of a team of the same kind and size."""
        ...


# What the players know.


@dataclass(frozen=True)
class View:
    """What a team's observation tells about each of its players, in its canonical frame."""

    pos: np.ndarray  # [B, N, 2]
    cos: np.ndarray  # [B, N] of the heading
    sin: np.ndarray  # [B, N]
    start: np.ndarray  # [B, N, 2] kick-off position of the current play
    sees_ball: np.ndarray  # [B, N] bool
    ball: np.ndarray  # [B, N, 2] where the player believes the ball is (0 when unknown)
    ball_vel: np.ndarray  # [B, N, 2]
    knows_ball: np.ndarray  # [B, N] bool: seen now, or remembered

    @classmethod
    def read(cls, obs: Observation) -> View:
        """Each player's own sighting (`SELF` absolute features plus the ego `BALL` vector)."""
        me, ball = obs[SELF].astype(np.float64), obs[BALL].astype(np.float64)
        pos = np.stack([me[..., 0] * LENGTH_SCALE, me[..., 1] * WIDTH_SCALE], axis=-1)
        cos, sin, sees = me[..., 2], me[..., 3], ball[..., 0] > 0.5
        return cls(
            pos=pos,
            cos=cos,
            sin=sin,
            start=np.stack([me[..., 6] * LENGTH_SCALE, me[..., 7] * WIDTH_SCALE], axis=-1),
            sees_ball=sees,
            ball=pos + ego_to_world(ego=ball[..., 1:3] * LENGTH_SCALE, cos=cos, sin=sin),
            ball_vel=ego_to_world(ego=ball[..., 3:5] * BALL_SPEED_SCALE, cos=cos, sin=sin),
            knows_ball=sees,
        )

    def ego(self, point: np.ndarray) -> np.ndarray:
        """Ego offsets [B, N, 2] of world points [B, N, 2]."""
        return world_to_ego(vec=point - self.pos, cos=self.cos, sin=self.sin)

    def ego_direction(self, vec: np.ndarray) -> np.ndarray:
        """World directions [B, N, 2] turned into the players' frames."""
        return world_to_ego(vec=vec, cos=self.cos, sin=self.sin)

    def take(self, players: slice) -> View:
        """The part of the view about `players` (a slice of the player axis)."""
        return View(**{f.name: getattr(self, f.name)[:, players] for f in fields(self)})

    def shared(self) -> View:
        """Every player knows the ball where a teammate sees it (from the nearest sighting)."""
        dist = np.where(self.sees_ball, norm(self.ball - self.pos), np.inf)
        games, nearest = np.arange(self.pos.shape[0]), np.argmin(dist, axis=1)  # [B]
        mine = self.sees_ball[..., None]
        sees = self.sees_ball | self.sees_ball.any(axis=1, keepdims=True)
        ball = np.where(mine, self.ball, self.ball[games, nearest][:, None])
        vel = np.where(mine, self.ball_vel, self.ball_vel[games, nearest][:, None])
        return replace(self, sees_ball=sees, ball=ball, ball_vel=vel, knows_ball=sees)


class BallMemory:
    """Each player's last sighting of the ball, rolled on (friction, no walls) for a while.

    A sighting is kept for `steps` steps after the ball goes out of sight and dropped at a
    kick-off (seen as a change of the player's start position) or on `reset`.
    """

    def __init__(self, *, steps: int, friction: float) -> None:
        self.steps, self.friction = steps, friction
        self._state: tuple[np.ndarray, ...] | None = None  # ball, velocity, age, start

    def reset(self) -> None:
        self._state = None

    def state_dict(self) -> dict[str, Any]:
        return {"sighting": None if self._state is None else [a.copy() for a in self._state]}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        sighting = state["sighting"]
        self._state = None if sighting is None else tuple(np.array(a) for a in sighting)

    def update(self, view: View) -> View:
        """`view` with the remembered ball filled in where it is out of sight."""
        if self._state is None or self._state[0].shape != view.pos.shape:
            never = np.full(view.pos.shape[:-1], np.inf)
            self._state = (np.zeros_like(view.pos), np.zeros_like(view.pos), never, view.start)
        ball, vel, age, start = self._state
        seen = view.sees_ball[..., None]
        ball = np.where(seen, view.ball, ball + vel)
        vel = np.where(seen, view.ball_vel, vel * self.friction)
        kickoff = np.any(start != view.start, axis=-1)
        age = np.where(view.sees_ball, 0.0, np.where(kickoff, np.inf, age + 1.0))
        self._state = (ball, vel, age, view.start)
        return replace(view, ball=ball, ball_vel=vel, knows_ball=age <= self.steps)


# The teams.


class RandomTeam:
    """Uniform actions in [-1, 1]² from `np.random.default_rng((seed, team))`."""

    def __init__(self, params: EnvParams, team: int, *, seed: int = 0) -> None:
        self.num_players = params.team_sizes[team]
        self._seed = (seed, team)
        self.rng = np.random.default_rng(self._seed)

    def act(self, obs: Observation) -> np.ndarray:
        b, n = _batch_shape(obs, self.num_players)
        return self.rng.uniform(-1.0, 1.0, (b, n, 2)).astype(ACTION_DTYPE)

    def reset(self) -> None:
        """Restart the random stream, so that a reset team repeats its actions."""
        self.rng = np.random.default_rng(self._seed)

    def state_dict(self) -> dict[str, Any]:
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.rng.bit_generator.state = dict(state["rng"])


@dataclass(eq=False)
class NaiveTeam:
    """Every player chases the ball and dribbles it at the opponents' goal (deterministic)."""

    params: EnvParams
    team: int
    _: KW_ONLY
    seed: int = 0  # unused
    close_distance: float = 5.0  # this near, an aligned player faces the goal before it runs
    face_tolerance: float = 0.6  # ... and runs once its heading is this near (rad)
    orbit_radius: float = 5.5  # `approach_point`
    lane: float = 4.0  # `approach_point`
    lead: float = 8.0  # `approach_point`
    clearance: float = 4.5  # `approach_point`
    kick_tolerance: float = 1.0  # `kick_guard` avoids kicks more than this off the aim (rad)
    aim_margin: float = 4.0  # the aim on the goal line stays this far inside the posts
    horizon: float = 20.0  # at most this many steps of ball motion are anticipated
    memory_steps: int = 4  # a ball out of sight is remembered this long

    def __post_init__(self) -> None:
        self.num_players = self.params.team_sizes[self.team]
        self.memory = BallMemory(steps=self.memory_steps, friction=self.params.friction)

    def act(self, obs: Observation) -> np.ndarray:
        _batch_shape(obs, self.num_players)
        return self.attack(self.memory.update(View.read(obs))).astype(ACTION_DTYPE)

    def reset(self) -> None:
        """Forget where the ball was."""
        self.memory.reset()

    def state_dict(self) -> dict[str, Any]:
        return {"memory": self.memory.state_dict()}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.memory.load_state_dict(state["memory"])

    def attack(self, view: View) -> np.ndarray:
        """Dribble a known ball at the goal, else look for it: actions [B, N, 2]."""
        p, ball = self.params, self.anticipate(view)
        post = p.goal_width / 2 - self.aim_margin
        aim = np.stack(
            [np.full_like(ball[..., 0], p.half_length), np.clip(ball[..., 1], -post, post)], -1
        )
        chase = self.dribble(view, ball, unit(aim - ball))
        turn = np.stack([np.zeros_like(ball[..., 0]), np.ones_like(ball[..., 0])], axis=-1)
        return np.where(view.knows_ball[..., None], chase, turn)  # turning clockwise to look

    def anticipate(self, view: View) -> np.ndarray:
        """Where each player can meet the ball it knows of [B, N, 2] (inside the pitch)."""
        p = self.params
        steps = np.clip(norm(view.ball - view.pos) / p.move_speed, 0, self.horizon)
        ball = predict_ball(
            ball=view.ball, ball_vel=view.ball_vel, steps=steps, friction=p.friction
        )
        return np.clip(ball, [-p.half_length, -p.half_width], [p.half_length, p.half_width])

    def dribble(self, view: View, ball: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """Actions [B, N, 2] that push `ball` [B, N, 2] along unit `direction` [B, N, 2]."""
        p = self.params
        target, aligned = approach_point(
            pos=view.pos,
            ball=ball,
            direction=direction,
            orbit_radius=self.orbit_radius,
            lane=self.lane,
            lead=self.lead,
            clearance=self.clearance,
        )
        run = steer(ego_target=view.ego(target), params=p)
        ego_dir = view.ego_direction(direction)
        rotate = turn_towards(ego_direction=ego_dir, params=p)
        left = np.abs(np.arctan2(ego_dir[..., 1], ego_dir[..., 0]) + p.turn_speed * rotate)
        face = np.stack([(left < self.face_tolerance).astype(np.float64), rotate], axis=-1)
        close = aligned & (norm(ball - view.pos) < self.close_distance)
        return kick_guard(
            ego_ball=view.ego(view.ball),
            actions=np.where(close[..., None], face, run),
            ego_direction=ego_dir,
            params=p,
            tolerance=self.kick_tolerance,
        )


@dataclass(eq=False, kw_only=True)
class TeamworkTeam(NaiveTeam):
    """Defenders before the own goal, attackers as in `NaiveTeam`; all share sightings.

    The first `defenders` shirts stand at `defender_spots` (facing the ball, or +x while no
    one knows where it is), with the line turned to the ball's bearing from the goal centre
    while the ball is within `mark_distance` of it. A defender whose spot is within
    `clear_distance` of the ball clears it: it dribbles it off `clear_angle` from +x towards
    the nearer sideline. Shared sightings keep defenders, who face upfield, informed.
    """

    defenders: int | None = None  # None: defender_count(team size)
    semicircle_radius: float = 18.0
    keeper_radius: float = 3.0
    spacing: float = 7.0  # between neighbours on the semicircle
    max_angle: float = 1.3  # the line ends within this angle from +x (rad)
    mark_distance: float = 45.0
    clear_distance: float = 30.0
    clear_angle: float = 0.5  # rad

    def __post_init__(self) -> None:
        super().__post_init__()
        n = self.num_players
        self.defenders = defender_count(n) if self.defenders is None else self.defenders
        if not 0 <= self.defenders <= n:
            raise ValueError(f"defenders must be in 0..{n}, got {self.defenders}")
        self.spots = self.line(np.zeros(self.defenders))  # [D, 2] with the ball far or unknown

    def act(self, obs: Observation) -> np.ndarray:
        _batch_shape(obs, self.num_players)
        view = self.memory.update(View.read(obs).shared())
        d = self.spots.shape[0]
        attack = self.attack(view.take(slice(d, None)))
        if not d:
            return attack.astype(ACTION_DTYPE)
        defend = self.defend(view.take(slice(0, d)))
        return np.concatenate([defend, attack], axis=1).astype(ACTION_DTYPE)

    def line(self, bearing: np.ndarray) -> np.ndarray:
        """The defenders' spots [..., D, 2] for a line centred on `bearing` [..., D]."""
        return defender_spots(
            bearing=bearing,
            count=int(self.defenders or 0),
            radius=self.semicircle_radius,
            keeper_radius=self.keeper_radius,
            spacing=self.spacing,
            max_angle=self.max_angle,
            half_length=self.params.half_length,
        )

    def defend(self, view: View) -> np.ndarray:
        """Clear a ball near the spot, else hold the spot: actions [B, D, 2]."""
        p, ball = self.params, self.anticipate(view)
        from_goal = ball + np.array([p.half_length, 0.0])
        marking = view.knows_ball & (norm(from_goal) < self.mark_distance)
        bearing = np.where(marking, np.arctan2(from_goal[..., 1], from_goal[..., 0]), 0.0)
        spots = self.line(bearing)  # [B, D, 2]
        side = np.where(ball[..., 1] >= 0.0, np.sin(self.clear_angle), -np.sin(self.clear_angle))
        away = np.stack([np.full_like(side, np.cos(self.clear_angle)), side], axis=-1)
        clear = self.dribble(view, ball, away)
        hold = steer(ego_target=view.ego(spots), params=p, backwards=True)
        look = np.where(view.knows_ball[..., None], view.ball - view.pos, np.array([1.0, 0.0]))
        rotate = turn_towards(ego_direction=view.ego_direction(look), params=p)
        stand = np.stack([hold[..., 0], rotate], axis=-1)
        on_spot = norm(spots - view.pos) < p.move_speed
        hold = np.where(on_spot[..., None], stand, hold)
        near = view.knows_ball & (norm(ball - spots) < self.clear_distance)
        return np.where(near[..., None], clear, hold)


@dataclass(eq=False)
class ChaserTeam:
    """Every player runs straight at the ball, the rule of the server's `rcss_naive`: turn
    to a ball more than `aim_tolerance` off the heading (standing, so the whole turn is one
    command on the server), else run at it at full speed; turn on the spot to find a ball
    out of sight. It never aims: the ball goes where the physics sends it, at the goal
    centre with `physics="rcss"` and `kick_aim="goal"` (deterministic)."""

    params: EnvParams
    team: int
    _: KW_ONLY
    seed: int = 0  # unused
    aim_tolerance: float = math.radians(10.0)

    def __post_init__(self) -> None:
        self.num_players = self.params.team_sizes[self.team]

    def act(self, obs: Observation) -> np.ndarray:
        _batch_shape(obs, self.num_players)
        ball = obs[BALL].astype(np.float64)
        sees = ball[..., 0] > 0.5
        off = np.arctan2(ball[..., 2], ball[..., 1])  # the ball's bearing, left positive
        rotate = np.where(sees, turn_towards(ego_direction=ball[..., 1:3], params=self.params), 1.0)
        move = np.where(sees & (np.abs(off) <= self.aim_tolerance), 1.0, 0.0)
        return np.stack([move, rotate], axis=-1).astype(ACTION_DTYPE)

    def reset(self) -> None:
        """No memory to forget."""

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        pass


def _batch_shape(obs: Observation, num_players: int) -> tuple[int, int]:
    b, n = obs[SELF].shape[:2]
    if n != num_players:
        raise ValueError(f"observation has {n} players per game, the team has {num_players}")
    return b, n


TEAM_REGISTRY: Final[dict[str, Callable[..., Team]]] = {
    RANDOM: RandomTeam,
    NAIVE: NaiveTeam,
    TEAMWORK: TeamworkTeam,
    CHASER: ChaserTeam,
}
PAPER_TEAMS: Final = (RANDOM, NAIVE, TEAMWORK)  # the paper's three, the default evaluations


def make_team(name: str, params: EnvParams, team: int, *, seed: int = 0, **options: Any) -> Team:
    """The handcrafted team `name` playing `team` (`HOME` or `AWAY`) in `params`' games.

    `options` are keyword parameters of the team's class (e.g. `clear_distance=20.0`).
    """
    if name not in TEAM_REGISTRY:
        raise ValueError(f"unknown team {name!r}; valid names: {', '.join(TEAM_REGISTRY)}")
    return TEAM_REGISTRY[name](params, team, seed=seed, **options)
