"""Episodes on rcssserver, run by the trainer: kick-off placements, referee calls, set pieces
and rewards, as pure functions of server-frame arrays.

- Placement (`spawn`): as football_env's kick-off, on the server's pitch. 11 a side with
  `spawn="formation"`: `FORMATION_11` scaled by (52.5 / 50, 34 / 35) plus uniform noise of
  ± `spawn_noise` (scaled the same way), clipped to the own half; otherwise uniform in the
  own half. Headings uniform; the right team mirrored through the centre spot. The ball at the
  centre or uniform within `ball_spawn_margin` of the lines (`ball_spawn`).
- Reset (`reset_commands`): `change_mode before_kick_off`, every player moved with zero
  velocity, the ball moved and stopped, `recover` (stamina), `start` on a fresh server, then
  `change_mode play_on`: one cycle, play runs on at once.
- Goals: the referee's `goal_l_N` / `goal_r_N` calls (`referee_calls`).
- Parking (`restore_commands`): a game left unstepped for a while runs cycles without
  commands; the trainer then puts every player and the ball back where they were, moving as
  they were, in the play mode they were in (`play_mode`: the referee's last call).
- Set pieces: while they are skipped (`skips_set_pieces`: `set_pieces="skip"`, or `"auto"`
  while shaping is on) every restart the referee calls is undone by the trainer in the next
  cycle (`restart_commands`): after the ball left the pitch (kick-in, corner, goal kick) it is
  put back where it would have crossed the line, 1 m inside, its velocity reflected and damped
  as football_env's walls do (`ball_back_in_play`); after a free kick, offside or foul call
  play simply goes on. With `set_pieces="play"` the server's rules apply (a set piece nobody
  takes becomes a drop ball after `drop_ball_time` cycles).
- Rewards (`shaped_rewards`, `goal_rewards`): football_env's `g + 0.1 b + 0.05 a` from the
  trainer's true state: b = the ball's displacement in the cycle (reported velocity over
  `ball_decay`) projected on the direction from the ball to the opponents' goal centre, a = the
  player's displacement (velocity over `player_decay`) projected on the direction to the
  ball, both at the start of the cycle. Speeds are rescaled to football_env's units (ball
  × 5 / ball_speed_max, player × 2 / player_speed_max) so the weights mean what they mean
  there. Velocities, not position differences, so the trainer's and the referee's moves
  earn nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np

from football_env.params import FORMATION_11, LENGTH_SCALE, WIDTH_SCALE, EnvParams
from rcss_bridge.contract.frames import Scales
from rcss_bridge.contract.observe import PlayerKey, Truth
from rcss_bridge.protocol import commands
from rcss_bridge.protocol.messages import Hear, Message
from rcss_bridge.protocol.playmodes import PlayMode, referee_event

SetPieces: TypeAlias = Literal["auto", "skip", "play"]
SET_PIECE_OPTIONS: tuple[SetPieces, ...] = ("auto", "skip", "play")
BALL_MARGIN = 1.0  # metres inside the lines where a ball that went out is put back
WALL_DAMPING = 0.6  # football_env's wall bounce: both velocity components times this

# Restarts after the ball left the pitch: the trainer puts it back.
BALL_OUT = frozenset(
    {
        PlayMode.KICK_IN_L,
        PlayMode.KICK_IN_R,
        PlayMode.CORNER_KICK_L,
        PlayMode.CORNER_KICK_R,
        PlayMode.GOAL_KICK_L,
        PlayMode.GOAL_KICK_R,
    }
)
# Modes that end by themselves or belong to the trainer: never undone.
NOT_SET_PIECES = frozenset(
    {
        PlayMode.PLAY_ON,
        PlayMode.BEFORE_KICK_OFF,
        PlayMode.TIME_OVER,
        PlayMode.GOAL_L,
        PlayMode.GOAL_R,
        PlayMode.DROP_BALL,
        PlayMode.FIRST_HALF_OVER,
        PlayMode.PAUSE,
        PlayMode.HUMAN_JUDGE,
    }
)


@dataclass(frozen=True)
class Placement:
    """Where a kick-off puts everything, in server coordinates."""

    pos: np.ndarray  # [P, 2]
    body: np.ndarray  # [P] degrees
    ball: np.ndarray  # [2]


def scaled_formation(*, half_length: float, half_width: float) -> np.ndarray:
    """football_env's `FORMATION_11` [11, 2] on a pitch of half sizes (half_length,
    half_width), in the left team's canonical frame (y up)."""
    return FORMATION_11 * np.array([half_length / LENGTH_SCALE, half_width / WIDTH_SCALE])


def spawn(
    *, rng: np.random.Generator, params: EnvParams, half_length: float, half_width: float
) -> Placement:
    """A kick-off placement of `params.team_sizes` players (home = left team first)."""
    hl, hw = half_length, half_width
    teams = []
    for size in params.team_sizes:
        if size == len(FORMATION_11) and params.spawn == "formation":
            noise = params.spawn_noise * np.array([hl / LENGTH_SCALE, hw / WIDTH_SCALE])
            pos = scaled_formation(half_length=hl, half_width=hw)
            pos = pos + rng.uniform(-noise, noise, size=pos.shape)
            pos = np.clip(pos, [-hl, -hw], [0.0, hw])
        else:
            pos = rng.uniform([-hl, -hw], [0.0, hw], size=(size, 2))
        heading = rng.uniform(-np.pi, np.pi, size=size)
        teams.append((pos, heading))
    (home, home_h), (away, away_h) = teams
    world = np.concatenate([home, -away])  # [P, 2] football frame: away mirrored
    heading = np.concatenate([home_h, away_h + np.pi])  # [P]
    if params.ball_spawn == "random":
        m = params.ball_spawn_margin
        ball = rng.uniform([-hl + m, -hw + m], [hl - m, hw - m])
    else:
        ball = np.zeros(2)
    body = (-np.degrees(heading) + 180.0) % 360.0 - 180.0  # y down: angles flip
    return Placement(pos=world * [1.0, -1.0], body=body, ball=ball * [1.0, -1.0])


def reset_commands(*, placement: Placement, keys: Sequence[PlayerKey], start: bool) -> list[str]:
    """The trainer's commands that set up a kick-off and play on (`start`: a fresh server,
    whose clock must be started)."""
    moves = [
        commands.move_player(team, unum, float(x), float(y), float(body), 0.0, 0.0)
        for (team, unum), (x, y), body in zip(keys, placement.pos, placement.body, strict=True)
    ]
    x, y = placement.ball
    return [
        commands.change_mode(PlayMode.BEFORE_KICK_OFF),
        *moves,
        commands.move_ball(float(x), float(y), 0.0, 0.0),
        commands.recover(),
        *([commands.start()] if start else []),
        commands.change_mode(PlayMode.PLAY_ON),
    ]


def restore_commands(*, truth: Truth, keys: Sequence[PlayerKey], mode: PlayMode) -> list[str]:
    """The trainer's commands that put every player and the ball back where `truth` has
    them, moving as they were, and the play mode back to `mode`: they undo the cycles a parked
    game ran without commands (`RcssGame.park`)."""
    moves = [
        commands.move_player(team, unum, float(x), float(y), float(body), float(vx), float(vy))
        for (team, unum), (x, y), body, (vx, vy) in zip(
            keys, truth.pos, truth.body, truth.vel, strict=True
        )
    ]
    (x, y), (vx, vy) = truth.ball_pos, truth.ball_vel
    return [
        *moves,
        commands.move_ball(float(x), float(y), float(vx), float(vy)),
        commands.change_mode(mode),
    ]


@dataclass(frozen=True)
class RefereeCalls:
    """What the referee called in one cycle: goals by side (left, right) and the restart
    that is pending at its end (None: play on, or nothing was called)."""

    goals: tuple[int, int] = (0, 0)
    restart: PlayMode | None = None


def referee_calls(messages: Sequence[Message]) -> RefereeCalls:
    """The referee's calls among the trainer's messages of one cycle."""
    goals = [0, 0]
    restart: PlayMode | None = None
    for message in messages:
        if not isinstance(message, Hear):
            continue
        event = referee_event(message)
        if event is None or event.play_mode is None:
            continue
        if event.is_goal:
            goals[0 if event.scoring_side == "l" else 1] += 1
            restart = None
        elif event.play_mode in NOT_SET_PIECES:
            restart = None
        else:
            restart = event.play_mode
    return RefereeCalls((goals[0], goals[1]), restart)


def play_mode(messages: Sequence[Message], current: PlayMode) -> PlayMode:
    """The play mode after the referee's calls among `messages` (`current` without any)."""
    for message in messages:
        if isinstance(message, Hear):
            event = referee_event(message)
            if event is not None and event.play_mode is not None:
                current = event.play_mode
    return current


def skips_set_pieces(*, set_pieces: SetPieces, shaping: bool) -> bool:
    """Whether the trainer undoes set pieces now."""
    return set_pieces == "skip" or (set_pieces == "auto" and shaping)


def ball_back_in_play(
    *,
    pos: np.ndarray,
    vel: np.ndarray,
    half_length: float,
    half_width: float,
    margin: float = BALL_MARGIN,
    damping: float = WALL_DAMPING,
) -> tuple[np.ndarray, np.ndarray]:
    """Where a ball at `pos [2]` moving `vel [2]` (its last cycle in play) goes back in, and
    how it moves on: at `pos + vel` clamped to `margin` inside the lines, each crossed line
    reflecting its velocity component and damping both."""
    limits = np.array([half_length - margin, half_width - margin])
    out_pos = pos + vel
    new_pos = np.clip(out_pos, -limits, limits)
    new_vel = np.array(vel, dtype=np.float64)
    for axis in (0, 1):
        if abs(out_pos[axis]) > limits[axis]:
            new_vel[axis] = -new_vel[axis]
            new_vel *= damping
    return new_pos, new_vel


def restart_commands(*, mode: PlayMode, before: Truth, scales: Scales) -> list[str]:
    """The trainer's commands that undo the restart `mode`, called after the cycle whose
    true state (ball in play) was `before`."""
    play_on = commands.change_mode(PlayMode.PLAY_ON)
    if mode not in BALL_OUT:
        return [play_on]
    pos, vel = ball_back_in_play(
        pos=before.ball_pos,
        vel=before.ball_vel,
        half_length=scales.half_length,
        half_width=scales.half_width,
    )
    ball = commands.move_ball(float(pos[0]), float(pos[1]), float(vel[0]), float(vel[1]))
    return [ball, play_on]


def _towards(*, origin: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Unit vectors `[..., 2]` from `origin` to `target` (zero where they coincide)."""
    offset = target - origin
    norm = np.linalg.norm(offset, axis=-1, keepdims=True)
    return np.divide(offset, norm, out=np.zeros_like(offset), where=norm > 0.0)


def shaped_rewards(
    *, before: Truth, after: Truth, n_home: int, params: EnvParams, scales: Scales
) -> np.ndarray:
    """The shaped terms `[P]` of one cycle from `before` to `after` (module docstring)."""
    ball_step = after.ball_vel / scales.ball_decay * (params.max_ball_speed / scales.ball_speed_max)
    goals = np.array([[scales.half_length, 0.0], [-scales.half_length, 0.0]])  # [2, 2]
    b = _towards(origin=before.ball_pos, target=goals) @ ball_step  # [2]: home, away
    player_step = after.vel / scales.player_decay * (params.move_speed / scales.player_speed_max)
    to_ball = _towards(origin=before.pos, target=before.ball_pos)  # [P, 2]
    a = np.sum(player_step * to_ball, axis=-1)  # [P]
    team_b = np.where(np.arange(len(a)) < n_home, b[0], b[1])
    return (params.player_reward_weight * a + params.ball_reward_weight * team_b).astype(np.float32)


def goal_rewards(
    *, goals: tuple[int, int], n_home: int, n_players: int, reward: float
) -> np.ndarray:
    """`[P]`: +reward per goal of the own team, -reward per goal conceded."""
    home = reward * (goals[0] - goals[1])
    return np.where(np.arange(n_players) < n_home, home, -home).astype(np.float32)
