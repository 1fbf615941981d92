"""The RoboCup 2D server's player and ball model, for football_env's `physics="rcss"`.

`EnvParams(physics="rcss")` plays football_env's games with rcssserver 19's rules of motion
(`football_env.server_kernels` applies them) on its pitch (105 x 68 m, a 14.02 m goal), so a
team trained there meets on the server what it trained on. The numbers are the server's
defaults for homogeneous players (`server_param` and `player_type` 0, as a client is told at
connect time); `python -m rcss_bridge.gap` records the live server and compares.

One cycle, as the server runs it (a player sends one body command a cycle; metres, cycles,
the server's parameter names):

- **command**: `[move, rotate]` becomes one command as the bridge's `simple` mode sends it
  (`rcss_bridge.contract.actions.simple_command`): a turn when the owed rotation reaches
  22.9°, else a kick of 100 when the ball is kickable (ahead, or with
  `EnvParams.kick_aim="goal"` at the centre of the goal the team attacks), else a dash of
  |move| · 100 forwards or backwards.
- **turn**: body += moment · (1 + u) / (1 + inertia_moment · speed), u ~ U(±player_rand).
- **kick**: the ball is kickable within player_size + ball_size + kickable_margin (1.085) of
  the player's centre; its acceleration is power · kick_power_rate · (1 − 0.25 · dir_diff /
  180° − 0.25 · gap / kickable_margin) in the kick's direction, plus noise of up to kick_rand
  · power / 100 · (pos_rate + speed_rate) in a uniform direction.
- **dash**: acceleration effort · power · dash_power_rate · dir_rate (1 ahead, side_dash_rate
  0.4 sideways, back_dash_rate 0.7 backwards) along body + direction; stamina −= power (at
  most stamina + extra_stamina).
- **move**: acceleration capped (player 1.0, ball 2.7); vel += acceleration; speed capped
  (1.05, 3.0); vel += noise of up to rand · speed (player 0.1, ball 0.05) in a uniform
  direction; pos += vel; vel ×= decay (0.4, 0.94).
- **collisions**: overlapping pairs (ball–player within 0.385 m, players within 0.6 m) are
  pushed apart about their midpoint, up to 10 rounds; whatever collided has vel ×= −0.1.
- **referee**: a goal when the ball crosses the goal line (x = ±52.585) within 7.07 m of the
  centre; a ball out of play is put back 1 m inside the lines, its velocity reflected and
  damped by 0.6, as the bridge's trainer does while set pieces are skipped.
- **stamina**: below 30 % of stamina_max effort and recovery fall, above 60 % effort rises;
  stamina += recovery · stamina_inc_max (45).

Noise draws come from each game's counter-based stream, so a game is still a pure function
of its state and actions; `EnvParams.rcss_noise` scales every random term (0: none).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ServerModel:
    """rcssserver 19's constants of motion (defaults: `server_param`, `player_type` 0)."""

    pitch_length: float = 105.0
    pitch_width: float = 68.0
    goal_width: float = 14.02
    goal_post_radius: float = 0.06
    pitch_margin: float = 5.0  # players stay within this of the lines
    player_size: float = 0.3
    ball_size: float = 0.085
    kickable_margin: float = 0.7
    player_decay: float = 0.4
    player_accel_max: float = 1.0
    player_speed_max: float = 1.05
    player_rand: float = 0.1
    dash_power_rate: float = 0.006
    max_dash_power: float = 100.0
    back_dash_rate: float = 0.7
    side_dash_rate: float = 0.4
    inertia_moment: float = 5.0
    max_moment: float = 180.0
    ball_decay: float = 0.94
    ball_rand: float = 0.05
    ball_speed_max: float = 3.0
    ball_accel_max: float = 2.7
    kick_power_rate: float = 0.027
    max_power: float = 100.0
    kick_rand: float = 0.1
    kick_power: float = 100.0  # the `simple` mode's kick (`SimulatorConfig.kick_power`)
    stamina_max: float = 8000.0
    stamina_inc_max: float = 45.0
    extra_stamina: float = 50.0
    effort_max: float = 1.0
    effort_min: float = 0.6
    effort_dec_thr: float = 0.3
    effort_dec: float = 0.005
    effort_inc_thr: float = 0.6
    effort_inc: float = 0.01
    recover_dec_thr: float = 0.3
    recover_dec: float = 0.002
    recover_min: float = 0.5
    collision_bounce: float = -0.1  # velocity factor of whatever collided
    ball_margin: float = 1.0  # a ball out of play comes back this far inside the lines
    wall_damping: float = 0.6  # and its velocity is reflected and damped by this

    @property
    def kickable_area(self) -> float:
        return self.player_size + self.ball_size + self.kickable_margin

    @property
    def turn_step(self) -> float:
        """Degrees one full `rotate` owes: football_env's 0.4 rad."""
        return math.degrees(0.4)


SERVER_MODEL = ServerModel()
