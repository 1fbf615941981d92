"""The gap between football_env's physics and the live server's, measured.

    python -m rcss_bridge.gap                          # record the server, print the table
    python -m rcss_bridge.gap --save gap.npz           # ... and keep the recordings
    python -m rcss_bridge.gap --load gap.npz           # the table of saved recordings

A 1v1 game on a live rcssserver (synchronous, set pieces skipped): for each scenario the
trainer places the players and the ball (`move_player`, `move_ball`, `recover`), then the
home player sends a fixed list of body commands, one a cycle, and the trainer's true state
is recorded after every cycle. The scenarios (`scenarios`): dashes of each power and
direction, turns at several speeds, kicks from each distance and angle of the ball, a
rolling ball, a dash into the ball and two players running into each other.

Each recording is then replayed in football_env (`predict`): from the recorded state of
every cycle one step ahead (one-step error) and from the first state the whole list open
loop (the error after `HORIZON` cycles), by

- `physics="rcss"` (`football_env.server_kernels.command_step_kernel`, the server's own
  commands, the server's noise off: the mean prediction), and
- the paper's physics (`football_env.kernels`), where a command has a `[move, rotate]`
  (a dash ahead or back, a turn; kicks and side dashes have none), in metres.

What remains for `physics="rcss"` is the server's noise (player_rand 0.1 of the speed, ball_rand
0.05, kick_rand), which no mean prediction removes.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from football_env import core
from football_env.kernels import kernel_params
from football_env.params import FORMATION_11, EnvParams
from football_env.server_kernels import DASH, KICK, NONE, TURN, command_step_kernel
from football_env.server_model import SERVER_MODEL, ServerModel
from football_env.state import EnvState, make_state
from rcss_bridge.contract import actions as A
from rcss_bridge.contract.observe import Truth
from rcss_bridge.env.config import RcssEnvConfig
from rcss_bridge.env.game import RcssGame
from rcss_bridge.protocol import commands
from rcss_bridge.protocol.landmarks import HALF_LENGTH, HALF_WIDTH
from rcss_bridge.server.process import ServerConfig

HORIZON = 10  # cycles of the open-loop prediction
KINDS = {NONE: "none", DASH: "dash", TURN: "turn", KICK: "kick"}
PARKED = (-30.0, 25.0)  # the away player's spot (server frame) when it plays no part
Command = tuple[float, float, float]  # kind, power or moment, direction (server degrees)


@dataclass(frozen=True)
class Scenario:
    """Where the players and the ball start (server frame) and the commands, per cycle."""

    group: str
    name: str
    players: tuple[tuple[float, float, float, float, float], ...]  # (x, y, body, vx, vy) x 2
    ball: tuple[float, float, float, float]  # x, y, vx, vy
    commands: tuple[tuple[Command, Command], ...]  # per cycle: (home, away)


@dataclass(frozen=True)
class Recording:
    """A scenario as the server played it: the true state before every command and after
    the last (`[K + 1, ...]`, server frame), and the commands (`[K, 2, 3]`)."""

    group: str
    name: str
    commands: np.ndarray  # [K, 2, 3]
    pos: np.ndarray  # [K + 1, 2, 2]
    body: np.ndarray  # [K + 1, 2] degrees
    vel: np.ndarray  # [K + 1, 2, 2]
    ball_pos: np.ndarray  # [K + 1, 2]
    ball_vel: np.ndarray  # [K + 1, 2]


def _still(x: float, y: float, body: float = 0.0) -> tuple[float, float, float, float, float]:
    return (x, y, body, 0.0, 0.0)


def scenarios() -> list[Scenario]:
    """The standard set: every command the bridge's action modes send, and contact."""
    idle: Command = (NONE, 0.0, 0.0)
    away = _still(*PARKED)
    far_ball = (20.0, -20.0, 0.0, 0.0)
    out: list[Scenario] = []
    for power in (30.0, 60.0, 100.0):
        for direction in (0.0, 45.0, 90.0, -90.0, 135.0, 180.0):
            body = 30.0 if direction else -60.0
            cmds = tuple(((DASH, power, direction), idle) for _ in range(HORIZON))
            out.append(Scenario("dash", f"power {power:.0f} dir {direction:.0f}",
                                (_still(0.0, 0.0, body), away), far_ball, cmds))  # fmt: skip
    for speed in (0.0, 0.3, 0.6):
        for moment in (30.0, 90.0, 180.0, -120.0):
            first = ((TURN, moment, 0.0), idle)
            rest = tuple(((DASH, 100.0, 0.0), idle) if k % 2 else ((TURN, moment, 0.0), idle)
                         for k in range(1, HORIZON))  # fmt: skip
            start = (0.0, 0.0, 10.0, speed, 0.0)
            out.append(Scenario("turn", f"moment {moment:.0f} speed {speed:.1f}",
                                (start, away), far_ball, (first, *rest)))  # fmt: skip
    for dist in (0.45, 0.75, 1.05):
        for angle in (0.0, 45.0, 90.0, 180.0):
            for kick_dir in (0.0, 60.0):
                body = 20.0
                a = math.radians(body + angle)
                ball = (dist * math.cos(a), dist * math.sin(a), 0.0, 0.0)
                cmds = (
                    ((KICK, 100.0, kick_dir), idle),
                    *((idle, idle) for _ in range(HORIZON - 1)),
                )
                out.append(Scenario("kick", f"dist {dist} angle {angle:.0f} dir {kick_dir:.0f}",
                                    (_still(0.0, 0.0, body), away), ball, cmds))  # fmt: skip
    for speed in (1.0, 2.0, 3.0):
        ball = (-10.0, 5.0, speed * math.cos(0.5), speed * math.sin(0.5))
        cmds = tuple((idle, idle) for _ in range(HORIZON))
        out.append(Scenario("rolling ball", f"speed {speed:.0f}", (_still(10.0, -10.0), away),
                            ball, cmds))  # fmt: skip
    dash: Command = (DASH, 100.0, 0.0)
    for offset in (0.0, 0.2):
        out.append(Scenario("collision", f"into the ball, offset {offset}",
                            (_still(0.0, 0.0), away), (2.5, offset, 0.0, 0.0),
                            tuple((dash, idle) for _ in range(HORIZON))))  # fmt: skip
        out.append(Scenario("collision", f"two players, offset {offset}",
                            (_still(0.0, 0.0), _still(3.0, offset, 180.0)), far_ball,
                            tuple((dash, dash) for _ in range(HORIZON))))  # fmt: skip
    return out


def record(items: Sequence[Scenario], *, binary: str | None = None) -> list[Recording]:
    """Play `items` on one live server (started here, closed after)."""
    params = EnvParams.for_team_size(1, episode_length=10**9, shaping=True)
    config = RcssEnvConfig(params=params, action_mode="hybrid", set_pieces="skip",
                           server=ServerConfig(binary=binary))  # fmt: skip
    game = RcssGame(config)
    limits = A.ActionLimits()
    rng = np.random.default_rng(0)
    recordings = []
    try:
        game.reset(rng)
        for item in items:
            setup = [
                commands.move_player(team, unum, x, y, body, vx, vy)
                for (team, unum), (x, y, body, vx, vy) in zip(game.keys, item.players, strict=True)
            ]
            setup += [commands.move_ball(*item.ball), commands.recover()]
            game.add_trainer_commands(setup)
            idle = np.stack([_action(A.NO_COMMAND, limits)] * 2)
            _checked(game.step(idle, rng))
            truths = [_truth(game)]
            for cycle in item.commands:
                acts = np.stack([_action(_body_command(c), limits) for c in cycle])
                _checked(game.step(acts, rng))
                truths.append(_truth(game))
            recordings.append(Recording(
                group=item.group, name=item.name,
                commands=np.array(item.commands, dtype=np.float64),
                pos=np.stack([t.pos for t in truths]), body=np.stack([t.body for t in truths]),
                vel=np.stack([t.vel for t in truths]),
                ball_pos=np.stack([t.ball_pos for t in truths]),
                ball_vel=np.stack([t.ball_vel for t in truths]),
            ))  # fmt: skip
    finally:
        game.close()
    return recordings


def _truth(game: RcssGame) -> Truth:
    if game.truth is None:
        raise RuntimeError("the trainer's state of the game did not arrive")
    return game.truth


def _body_command(command: Command) -> A.BodyCommand:
    kind, value, direction = command
    name = KINDS[kind]
    return A.NO_COMMAND if name == "none" else A.BodyCommand(name, value, direction)  # type: ignore[arg-type]


def _action(command: A.BodyCommand, limits: A.ActionLimits) -> np.ndarray:
    return A.hybrid_action(command=command, limits=limits)


def _checked(step: object) -> None:
    failed = getattr(step, "failed", None)
    if failed:
        raise RuntimeError(f"the server broke off the recording: {failed}")


def save(recordings: Sequence[Recording], path: Path) -> None:
    arrays: dict[str, np.ndarray] = {}
    for k, r in enumerate(recordings):
        for name in ("commands", "pos", "body", "vel", "ball_pos", "ball_vel"):
            arrays[f"{k}/{name}"] = getattr(r, name)
        arrays[f"{k}/label"] = np.array([r.group, r.name])
    np.savez_compressed(path, **arrays)  # type: ignore[arg-type]


def load(path: Path) -> list[Recording]:
    with np.load(path) as data:
        count = len({key.split("/")[0] for key in data.files})
        out = []
        for k in range(count):
            group, name = (str(s) for s in data[f"{k}/label"])
            fields = {n: data[f"{k}/{n}"] for n in ("commands", "pos", "body", "vel", "ball_pos",
                                                     "ball_vel")}  # fmt: skip
            out.append(Recording(group=group, name=name, **fields))
    return out


# -- prediction ----------------------------------------------------------------------------

RCSS = EnvParams.rcss(1, episode_length=10**9, shaping=False, rcss_noise=0.0)
PAPER = EnvParams.for_team_size(1, episode_length=10**9, shaping=False)
TO_PAPER = np.array([50.0 / HALF_LENGTH, 35.0 / HALF_WIDTH])  # metres -> paper units
Y_UP = np.array([1.0, -1.0])  # the server's y points down


@dataclass(frozen=True)
class Errors:
    """Mean errors of one model on one recording (metres, degrees); NaN: no prediction."""

    player_1: float
    ball_1: float
    heading_1: float
    player_h: float
    ball_h: float


def _state(r: Recording, k: int, params: EnvParams, units: np.ndarray) -> EnvState:
    """Cycle k of `r` as a football_env state (football frame, `units` per metre); the
    velocities as the server reports them (the paper's player velocities play no part)."""
    return make_state(
        params,
        pos=r.pos[k] * Y_UP * units,
        heading=-np.radians(r.body[k]),
        vel=r.vel[k] * Y_UP * units,
        ball_pos=r.ball_pos[k] * Y_UP * units,
        ball_vel=r.ball_vel[k] * Y_UP * units,
    )


def _rcss_step(state: EnvState, cmd: np.ndarray, model: ServerModel) -> None:
    out = core.empty_step_output(1, 2)
    kp = kernel_params(RCSS, model)
    code = command_step_kernel(state.arrays(), FORMATION_11, kp, cmd[None], False,
                               out.rewards, out.goals, out.done, out.final_score)  # fmt: skip
    if code >= 0:
        raise ValueError("non-finite command")


def _paper_action(cmd: np.ndarray, speed: np.ndarray) -> np.ndarray | None:
    """`[2, 2]` paper actions of the commands `[2, 3]`, None when one has none."""
    actions = np.zeros((2, 2))
    for p, (kind, value, direction) in enumerate(cmd):
        if kind == DASH and direction in (0.0, 180.0):
            actions[p, 0] = value / 100.0 * (1.0 if direction == 0.0 else -1.0)
        elif kind == TURN:
            turned = A.body_turn(command=A.BodyCommand("turn", value), speed=float(speed[p]),
                                 inertia_moment=SERVER_MODEL.inertia_moment)  # fmt: skip
            actions[p, 1] = turned / A.TURN_STEP
        elif kind != NONE:
            return None
    return actions


def _rows(r: Recording, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return r.pos[k], r.body[k], r.ball_pos[k]


def predict(r: Recording, physics: str, model: ServerModel = SERVER_MODEL) -> Errors:
    """One-step and open-loop errors of `physics` ("rcss", with the server constants
    `model`, or "paper") on `r`."""
    params, units = (RCSS, np.ones(2)) if physics == "rcss" else (PAPER, TO_PAPER)
    steps = len(r.commands)
    one: dict[str, list[float]] = {"player": [], "ball": [], "heading": []}
    state = _state(r, 0, params, units)
    open_loop: tuple[float, float] = (math.nan, math.nan)
    for k in range(steps):
        speed = np.linalg.norm(r.vel[k], axis=-1)
        here = _state(r, k, params, units)
        for s, keep in ((here, True), (state, False)):
            if physics == "rcss":
                _rcss_step(s, r.commands[k], model)
            else:
                action = _paper_action(r.commands[k], speed)
                if action is None:
                    return Errors(*(math.nan,) * 5)
                core.step(s, action[None], params, auto_reset=False, inplace=True)
            if keep:
                pos, body, ball = _rows(r, k + 1)
                one["player"].append(_dist(s.pos[0], pos, units).mean())
                one["ball"].append(float(_dist(s.ball_pos[0][None], ball[None], units)[0]))
                turned = np.degrees(-s.heading[0]) - body
                one["heading"].append(float(np.abs((turned + 180.0) % 360.0 - 180.0).mean()))
        if k + 1 == steps:
            pos, _, ball = _rows(r, steps)
            open_loop = (float(_dist(state.pos[0], pos, units).mean()),
                         float(_dist(state.ball_pos[0][None], ball[None], units)[0]))  # fmt: skip
    return Errors(float(np.mean(one["player"])), float(np.mean(one["ball"])),
                  float(np.mean(one["heading"])), *open_loop)  # fmt: skip


def _dist(predicted: np.ndarray, server: np.ndarray, units: np.ndarray) -> np.ndarray:
    """Distances (metres) between football-frame predictions and server-frame positions."""
    return np.linalg.norm(predicted / units * Y_UP - server, axis=-1)


# -- fitting -------------------------------------------------------------------------------

FITTED = ("player_decay", "dash_power_rate", "back_dash_rate", "side_dash_rate",
          "inertia_moment", "ball_decay", "kick_power_rate")  # fmt: skip
FREE_BALL = SERVER_MODEL.kickable_area + 0.5  # metres from every player: no kick, no collision


def fit(recordings: Sequence[Recording]) -> ServerModel:
    """The constants in `FITTED`, by least squares of the server's own equations of motion
    on `recordings` (the others stay the server's defaults; its noise has mean 0):

    - ball decay: v' = decay · v, over the cycles the ball rolls free;
    - player decay, dash power rate and the back and side rates: v' = decay · v +
      decay · dash_power_rate · rate(dir) · power · (cos, sin)(body + dir), over the dashes;
    - inertia moment: moment / turned − 1 = inertia · speed, over the turns;
    - kick power rate: |v'| / ball_decay = kick_power_rate · power · (1 − 0.25 · dir_diff /
      180° − 0.25 · gap / kickable_margin), over the kicks of a ball at rest below the
      acceleration cap.
    """
    m = SERVER_MODEL
    ball_decay = _ball_decay(recordings)
    decay, dash_rate, rates = _dash(recordings)
    side = [rates[d] for d in (90.0, -90.0) if d in rates]
    return replace(
        m,
        ball_decay=ball_decay,
        player_decay=decay,
        dash_power_rate=dash_rate,
        back_dash_rate=rates.get(180.0, m.back_dash_rate),
        side_dash_rate=float(np.mean(side)) if side else m.side_dash_rate,
        inertia_moment=_inertia(recordings),
        kick_power_rate=_kick_rate(recordings, ball_decay),
    )


def _free_ball_cycles(r: Recording) -> Iterator[int]:
    for k in range(len(r.commands)):
        kicked = bool(np.any(r.commands[k, :, 0] == KICK))
        near = min(np.linalg.norm(r.pos[j] - r.ball_pos[j], axis=-1).min() for j in (k, k + 1))
        inside = np.all(np.abs(r.ball_pos[k + 1]) < (HALF_LENGTH - 1.0, HALF_WIDTH - 1.0))
        if not kicked and near > FREE_BALL and inside and np.linalg.norm(r.ball_vel[k]) > 0.05:
            yield k


def _ball_decay(recordings: Sequence[Recording]) -> float:
    now = [r.ball_vel[k] for r in recordings for k in _free_ball_cycles(r)]
    after = [r.ball_vel[k + 1] for r in recordings for k in _free_ball_cycles(r)]
    if not now:
        raise ValueError("no recording has a rolling ball: cannot fit ball_decay")
    v, w = np.concatenate(now), np.concatenate(after)
    return float(v @ w / (v @ v))


def _dash(recordings: Sequence[Recording]) -> tuple[float, float, dict[float, float]]:
    """(decay, dash power rate, rate of each dash direction) from the home player's dashes."""
    rows: list[tuple[np.ndarray, float, np.ndarray]] = []  # (v, dir, power · unit) per cycle
    after: list[np.ndarray] = []
    for r in recordings:
        if r.group != "dash":
            continue
        for k in range(len(r.commands)):
            _, power, direction = r.commands[k, 0]
            unit = np.radians(r.body[k, 0] + direction)
            rows.append(
                (r.vel[k, 0], float(direction), power * np.array([np.cos(unit), np.sin(unit)]))
            )
            after.append(r.vel[k + 1, 0])
    if not rows:
        raise ValueError("no recording has a dash: cannot fit the player's constants")
    directions = sorted({d for _, d, _ in rows})
    design = np.zeros((2 * len(rows), 1 + len(directions)))
    for i, (v, d, push) in enumerate(rows):
        design[2 * i : 2 * i + 2, 0] = v
        design[2 * i : 2 * i + 2, 1 + directions.index(d)] = push
    coef = np.linalg.lstsq(design, np.concatenate(after), rcond=None)[0]
    decay = float(coef[0])
    ahead = coef[1 + directions.index(0.0)] if 0.0 in directions else np.nan
    rates = {d: float(coef[1 + j] / ahead) for j, d in enumerate(directions)}
    return decay, float(ahead / decay), rates


def _inertia(recordings: Sequence[Recording]) -> float:
    x, speed = [], []
    for r in recordings:
        for k in range(len(r.commands)):
            kind, moment, _ = r.commands[k, 0]
            turned = (r.body[k + 1, 0] - r.body[k, 0] + 180.0) % 360.0 - 180.0
            s = float(np.linalg.norm(r.vel[k, 0]))
            if kind == TURN and abs(turned) > 1.0 and s > 0.01:
                x.append(moment / turned - 1.0)
                speed.append(s)
    if not x:
        raise ValueError("no recording turns a moving player: cannot fit inertia_moment")
    xs, ss = np.array(x), np.array(speed)
    return float(xs @ ss / (ss @ ss))


def _kick_rate(recordings: Sequence[Recording], ball_decay: float) -> float:
    m = SERVER_MODEL
    accel, push = [], []
    for r in recordings:
        kind, power, _ = r.commands[0, 0]
        if kind != KICK or np.linalg.norm(r.ball_vel[0]) > 1e-6:
            continue
        rel = r.ball_pos[0] - r.pos[0, 0]
        dist = float(np.linalg.norm(rel))
        if dist > m.kickable_area:
            continue
        dir_diff = abs(
            (math.degrees(math.atan2(rel[1], rel[0])) - r.body[0, 0] + 180.0) % 360.0 - 180.0
        )
        gap = max(0.0, dist - m.player_size - m.ball_size)
        effective = power * (1.0 - 0.25 * dir_diff / 180.0 - 0.25 * gap / m.kickable_margin)
        if effective * m.kick_power_rate < 0.95 * m.ball_accel_max:  # below the cap
            accel.append(float(np.linalg.norm(r.ball_vel[1])) / ball_decay)
            push.append(effective)
    if not accel:
        raise ValueError("no recording kicks a ball at rest: cannot fit kick_power_rate")
    a, e = np.array(accel), np.array(push)
    return float(a @ e / (e @ e))


def split(recordings: Sequence[Recording]) -> tuple[list[Recording], list[Recording]]:
    """(fit, held out): every other recording of each scenario group."""
    fit_on: list[Recording] = []
    held: list[Recording] = []
    for group in dict.fromkeys(r.group for r in recordings):
        runs = [r for r in recordings if r.group == group]
        fit_on += runs[0::2]
        held += runs[1::2]
    return fit_on, held


# -- tables --------------------------------------------------------------------------------


def constants_table(fitted: ServerModel) -> Iterator[str]:
    """Markdown rows: each fitted constant beside the server's default."""
    yield "| constant | server default | fitted |"
    yield "|---|---:|---:|"
    for name in FITTED:
        yield f"| {name} | {getattr(SERVER_MODEL, name):g} | {getattr(fitted, name):.4g} |"


def table(recordings: Sequence[Recording], fitted: ServerModel | None = None) -> Iterator[str]:
    """Markdown rows: per scenario group and model, the mean errors."""
    yield (
        "| scenarios | runs | model | player, 1 cycle (m) | ball, 1 cycle (m) | heading, 1 cycle"
        f" (°) | player, {HORIZON} cycles (m) | ball, {HORIZON} cycles (m) |"
    )
    yield "|---|---:|---|---:|---:|---:|---:|---:|"
    models: list[tuple[str, str, ServerModel]] = [("rcss", '`physics="rcss"`', SERVER_MODEL)]
    if fitted is not None:
        models.append(("rcss", '`physics="rcss"`, fitted', fitted))
    models.append(("paper", "paper's physics", SERVER_MODEL))
    for group in dict.fromkeys(r.group for r in recordings):
        runs = [r for r in recordings if r.group == group]
        for physics, label, model in models:
            errors = [predict(r, physics, model) for r in runs]
            valid = [e for e in errors if not math.isnan(e.player_1)]
            if not valid:
                yield f"| {group} | {len(runs)} | {label} | — | — | — | — | — |"
                continue
            mean = {f: np.mean([getattr(e, f) for e in valid]) for f in Errors.__dataclass_fields__}
            note = "" if len(valid) == len(runs) else f" ({len(valid)} with a [move, rotate])"
            yield (f"| {group} | {len(runs)}{note} | {label} | {mean['player_1']:.3f} | "
                   f"{mean['ball_1']:.3f} | {mean['heading_1']:.2f} | {mean['player_h']:.3f} | "
                   f"{mean['ball_h']:.3f} |")  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--save", type=Path, help="keep the recordings (.npz)")
    parser.add_argument("--load", type=Path, help="recordings to replay instead of a server")
    parser.add_argument("--binary", help="the rcssserver to run (default: on PATH)")
    args = parser.parse_args(argv)
    if args.load is not None:
        if not args.load.is_file():
            parser.error(f"--load: no file {args.load}")
        recordings = load(args.load)
    else:
        recordings = record(scenarios(), binary=args.binary)
        if args.save is not None:
            save(recordings, args.save)
    fit_on, held = split(recordings)
    fitted = fit(fit_on)
    print(f"Constants fitted on {len(fit_on)} recordings:\n")
    for row in constants_table(fitted):
        print(row)
    print(f"\nErrors on the {len(held)} held-out recordings (the server's noise on):\n")
    for row in table(held, fitted):
        print(row)


if __name__ == "__main__":
    main()
