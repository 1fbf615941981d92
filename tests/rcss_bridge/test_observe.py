"""The observation mapping: parity with football_env's `observe` on the same state (cone
view and global state), what a see shows by hand, and a recorded see against the truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from football_env.observation import (
    BALL,
    G_BALL,
    G_OPPONENTS,
    G_TEAM,
    OPPONENTS,
    OPPONENTS_MASK,
    SELF,
    TEAMMATES,
    TEAMMATES_MASK,
    observe,
)
from football_env.params import LENGTH_SCALE, WIDTH_SCALE, EnvParams
from football_env.state import make_state
from rcss_bridge.contract.frames import Scales
from rcss_bridge.contract.observe import (
    Truth,
    cone_view,
    entity_features,
    entity_order,
    global_state,
    pack,
    see_view,
    self_features,
)
from rcss_bridge.perception.localisation import Localiser, Pose
from rcss_bridge.perception.see import SeenObject, SeenWorld, ball_after, seen_object, seen_world
from rcss_bridge.protocol.messages import FullState, See, SeenBall, SeenPlayer, SenseBody, Think
from rcss_bridge.protocol.parse import parse_message

# football_env's units: with these scales the bridge's features are football_env's exactly
# (positions / 50 and / 35, ball speeds / 5, player steps / 2, velocity = last displacement).
FOOTBALL_UNITS = Scales(
    half_length=LENGTH_SCALE,
    half_width=WIDTH_SCALE,
    ball_speed_max=5.0,
    player_speed_max=2.0,
    player_decay=1.0,
)


def to_server(xy: np.ndarray) -> np.ndarray:
    return xy * np.array([1.0, -1.0])  # football_env's y is up, the server's down


@pytest.mark.parametrize("sizes", [(3, 2), (1, 4)])
def test_cone_view_and_global_state_equal_football_env(sizes):
    rng = np.random.default_rng(sum(sizes))
    params = EnvParams(team_sizes=sizes, episode_length=400)
    p = params.num_players
    state = make_state(
        params,
        pos=rng.uniform([-50, -35], [50, 35], size=(p, 2)),
        heading=rng.uniform(-np.pi, np.pi, size=p),
        ball_pos=rng.uniform([-50, -35], [50, 35]),
        ball_vel=rng.uniform(-3, 3, size=2),
        vel=rng.uniform(-2, 2, size=(p, 2)),
        last_action=rng.uniform(-1, 1, size=(p, 2)),
        start_pos=rng.uniform([-50, -35], [50, 35], size=(p, 2)),
        t=100,
    )
    truth = Truth(
        pos=to_server(state.pos[0]),
        body=-np.degrees(state.heading[0]),
        vel=to_server(state.vel[0]),
        ball_pos=to_server(state.ball_pos[0]),
        ball_vel=to_server(state.ball_vel[0]),
    )
    last_action = state.last_action[0]
    start = to_server(state.start_pos[0])
    members = (np.arange(sizes[0]), np.arange(sizes[0], p))
    for team, side in ((0, "l"), (1, "r")):
        expected, expected_global = observe(state, params, team)
        own, opp = members[team], members[1 - team]
        me = self_features(
            pos=truth.pos[own],
            body=truth.body[own],
            last_action=last_action[own],
            start=start[own],
            remaining=0.75,  # (400 - 100) / 400
            side=side,
            scales=FOOTBALL_UNITS,
        )
        ball, entities, mask = cone_view(
            truth=truth, own=own, opp=opp, last_action=last_action, scales=FOOTBALL_UNITS
        )
        obs = pack(me, ball, entities, mask, len(own) - 1)
        for key in (SELF, BALL, TEAMMATES, TEAMMATES_MASK, OPPONENTS, OPPONENTS_MASK):
            assert obs[key] == pytest.approx(expected[key][0], abs=1e-5), key
        glob = global_state(
            truth=truth,
            own=own,
            opp=opp,
            start=start,
            last_action=last_action,
            remaining=0.75,
            side=side,
            scales=FOOTBALL_UNITS,
        )
        for key in (G_BALL, G_TEAM, G_OPPONENTS):
            assert glob[key] == pytest.approx(expected_global[key][0], abs=1e-5), key


def test_self_features_worked_example():
    # the right team's player at (10, 5) facing 180 (the left goal): y up (10, -5), turned
    # by pi (-10, 5), facing +x; started at (20, 0) -> (-20, 0); half the episode left
    me = self_features(
        pos=np.array([[10.0, 5.0]]),
        body=np.array([180.0]),
        last_action=np.array([[0.5, -1.0]]),
        start=np.array([[20.0, 0.0]]),
        remaining=0.5,
        side="r",
        scales=Scales(),
    )
    expected = [-10 / 52.5, 5 / 34, 1.0, 0.0, 0.5, -1.0, -20 / 52.5, 0.0, 0.5]
    assert me[0] == pytest.approx(expected, abs=1e-6)


def test_entity_order():
    # team (0, 1, 2) against (3, 4): each sees its teammates in shirt order, then opponents
    assert entity_order(np.arange(3), np.arange(3, 5)).tolist() == [
        [1, 2, 3, 4],
        [0, 2, 3, 4],
        [0, 1, 3, 4],
    ]


def test_entity_features_masks_behind_and_unknown():
    # observer at the origin facing +y (90, down the monitor): (0, 10) is 10 ahead,
    # (0, -10) behind; the third is ahead but not known
    features, mask = entity_features(
        origin=np.zeros((1, 2)),
        body=np.array([90.0]),
        pos=np.array([[[0.0, 10.0], [0.0, -10.0], [1.0, 5.0]]]),
        heading=np.array([[np.nan, 90.0, 0.0]]),
        vel=np.array([[[0.0, 0.21], [0.0, 0.0], [0.0, 0.0]]]),
        action=np.ones((1, 3, 2)),
        known=np.array([[True, True, False]]),
        scales=Scales(),
    )
    assert mask.tolist() == [[1.0, 0.0, 0.0]]
    # ego (10, 0) / 52.5; heading unknown: (0, 0); velocity 0.21 / 0.4 / 1.05 = 0.5 ahead
    assert features[0, 0] == pytest.approx([10 / 52.5, 0, 0, 0, 0.5, 0, 1, 1], abs=1e-6)
    assert not features[0, 1:].any()


def test_seen_object_worked_example():
    # pose at the origin, head 0; seen at 10 m, direction 90: at (0, 10). The distance grows
    # by 1 and the direction by degrees(0.1): v_rel = 1 * e_r + 0.1 * 10 * e_t with
    # e_r = (0, 1), e_t = (-1, 0), i.e. (-1, 1); plus the observer's own (0.5, 0)
    seen = seen_object(
        pose=Pose(0.0, 0.0, head=0.0, neck=0.0, landmarks=2),
        own_vel=(0.5, 0.0),
        distance=10.0,
        direction=90.0,
        dist_change=1.0,
        dir_change=math.degrees(0.1),
        body_dir=-30.0,
    )
    assert seen.pos == pytest.approx((0.0, 10.0))
    assert seen.vel == pytest.approx((-0.5, 1.0))
    assert seen.body == -30.0


def test_ball_after():
    # decay 0.94: after 2 cycles the ball moved v (1 + 0.94) and moves at v 0.94^2
    pos, vel = ball_after(
        pos=np.array([[1.0, 2.0]]), vel=np.array([[1.0, -1.0]]), cycles=np.array([2]),
        decay=0.94,
    )  # fmt: skip
    assert pos[0] == pytest.approx([2.94, 0.06])
    assert vel[0] == pytest.approx([0.8836, -0.8836])


def see_of(*players: SeenPlayer, ball: SeenBall | None = None) -> See:
    return See(time=10, landmarks=(), lines=(), ball=ball, players=players)


def test_see_view_fills_slots_by_name_then_nearest():
    # home 0 at the origin facing +x sees home 1 by name at 10 m ahead, two away players
    # without numbers (at 20 m and 5 m) and the ball 8 m ahead, 2 cycles ago, not moving
    pose = Pose(0.0, 0.0, head=0.0, neck=0.0, landmarks=2)
    world = seen_world(
        see=see_of(
            SeenPlayer("home", 2, False, 10.0, 0.0, 0.0, 0.0, body_dir=90.0),
            SeenPlayer("away", None, False, 20.0, 0.0),
            SeenPlayer("away", None, False, 5.0, 0.0),
            ball=SeenBall(8.0, 0.0, 0.0, 0.0),
        ),
        pose=pose,
        own_vel=(0.0, 0.0),
        cycle=3,
    )
    keys = [("home", 1), ("home", 2), ("away", 1), ("away", 2), ("away", 3)]
    ball, entities, mask = see_view(
        worlds=[world, None],
        now=5,
        origin=np.zeros((2, 2)),
        body=np.zeros(2),
        keys=keys,
        own=np.arange(2),
        opp=np.arange(2, 5),
        last_action=np.full((5, 2), 0.5),
        scales=Scales(),
    )
    assert ball[0] == pytest.approx([1, 8 / 52.5, 0, 0, 0], abs=1e-6)
    assert not ball[1].any()  # the second player saw nothing
    assert mask.tolist() == [[1, 1, 1, 0], [0, 0, 0, 0]]
    # teammate home 2: ahead 10, body 90 relative: cos 0, sin -1 (clockwise, y up), its action
    assert entities[0, 0] == pytest.approx([10 / 52.5, 0, 0, -1, 0, 0, 0.5, 0.5], abs=1e-6)
    # away 1 and 2 take the nearer (5 m) then the farther (20 m); their actions are unknown
    assert entities[0, 1] == pytest.approx([5 / 52.5, 0, 0, 0, 0, 0, 0, 0], abs=1e-6)
    assert entities[0, 2] == pytest.approx([20 / 52.5, 0, 0, 0, 0, 0, 0, 0], abs=1e-6)


def test_see_view_follows_the_observers_own_turn():
    # the ball seen at (8, 0) a cycle ago; the player has since turned 45 degrees clockwise
    # (towards +y), so the ball is ahead and to its left now
    world = SeenWorld(cycle=1, ball=SeenObject((8.0, 0.0), (0.0, 0.0)))
    ball, _, _ = see_view(
        worlds=[world],
        now=2,
        origin=np.zeros((1, 2)),
        body=np.array([45.0]),
        keys=[("home", 1)],
        own=np.arange(1),
        opp=np.arange(0),
        last_action=np.zeros((1, 2)),
        scales=Scales(),
    )
    # ego (8 cos 45, 8 sin 45) = (5.657, 5.657)
    assert ball[0] == pytest.approx([1, 5.657 / 52.5, 5.657 / 52.5, 0, 0], abs=1e-4)


def test_recorded_see_against_the_true_state(transcripts):
    # fullstate_cycles.txt: Alpha 2 sees the ball (true position in its fullstate) and Beta 1
    # far away without a number; each see placed with the fitted pose lands near the truth
    # (the server quantises object distances in log steps of 0.1: about 5%)
    localiser = Localiser(player_decay=0.459309)  # Alpha 2 is player type 1
    body = see = state = None
    checked = 0
    for line in transcripts.received("fullstate_cycles.txt"):
        message = parse_message(line)
        if isinstance(message, SenseBody):
            body, see, state = message, None, None
        elif isinstance(message, See):
            see = message
        elif isinstance(message, FullState):
            state = message
        elif isinstance(message, Think) and body is not None:
            pose = localiser.update(body, see)
            if see is None or see.ball is None or state is None or pose is None:
                continue
            world = seen_world(see=see, pose=pose, own_vel=(0.0, 0.0), cycle=0)
            assert world.ball is not None
            true_ball = (state.ball.x, state.ball.y)
            assert math.dist(world.ball.pos, true_ball) < 0.06 * see.ball.distance
            (beta,) = [p for p in state.players if p.side == "r"]
            (far,) = world.unnamed["Beta"]
            assert math.dist(far.pos, (beta.x, beta.y)) < 0.06 * 60.3
            checked += 1
    assert checked == 3
