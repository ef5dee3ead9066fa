import math

import numpy as np
import pytest

from deniednav.sim.geometry import compile_map
from deniednav.sim.maps import load_map
from deniednav.sim.robot import RobotParams, advance_robots

BODY = compile_map(load_map("empty")).at_height(0.14)
INNER_FACE = 4.95
FRONT = 0.25 - 0.045  # the body disk reaches this far ahead of the reference point


NO_RAMP = RobotParams(wheel_ramp=False)


def step(pose, action, params=NO_RAMP, wheels=None, dt=0.2):
    poses = np.array([pose], dtype=float)
    w = np.zeros((1, 2)) if wheels is None else np.array([wheels], dtype=float)
    collided = advance_robots(poses, w, np.array([action], dtype=float), dt, params, BODY)
    return poses[0], w[0], bool(collided[0])


def test_straight_line_is_exact():
    pose, _, hit = step([0.0, 0.0, 0.0], [1.0, 0.0])
    assert not hit and np.allclose(pose, [0.2, 0.0, 0.0])


def test_constant_turn_is_an_exact_arc():
    pose, _, _ = step([0.0, 0.0, 0.0], [0.5, 1.0])
    r = 0.5  # v / w
    assert np.allclose(pose, [r * math.sin(0.2), r * (1 - math.cos(0.2)), 0.2])


def test_positive_w_turns_left():
    pose, _, _ = step([0.0, 0.0, 0.0], [0.0, 1.0])
    assert pose[2] == pytest.approx(0.2)


@pytest.mark.parametrize(("gap", "collides"), [(0.19, True), (0.199, True), (0.201, False), (0.21, False)])
def test_collision_when_the_disk_touches_the_wall_to_the_centimetre(gap, collides):
    # The reference point starts so that the disk front is `gap` from the wall; the step moves it 0.2 m.
    x = INNER_FACE - gap - FRONT
    pose, wheels, hit = step([x, 0.0, 0.0], [1.0, 0.0])
    assert hit is collides
    if hit:
        assert pose[0] - x < 0.2 and pose[0] + FRONT <= INNER_FACE  # left at the last collision-free point
        assert np.all(wheels == 0)


def test_turn_on_the_spot_next_to_a_wall_does_not_collide():
    poses = np.array([[INNER_FACE - 0.3, 0.0, math.pi / 2]])
    wheels = np.zeros((1, 2))
    for _ in range(40):
        hit = advance_robots(poses, wheels, np.array([[0.0, 1.0]]), 0.2, RobotParams(), BODY)
        assert not hit[0]
    assert np.allclose(poses[0, :2], [INNER_FACE - 0.3, 0.0])


def test_fast_turn_into_a_wall_is_caught_mid_step():
    # Ends the step clear of the wall, but sweeps through it on the way (the swept check must see it).
    params = RobotParams(wheel_ramp=False)
    start = [INNER_FACE - 0.5, 0.0, 0.0]
    pose, _, hit = step(start, [1.0, 1.0], params, dt=2.0 * math.pi)  # a full circle of radius 1 m
    assert hit


def test_wheel_ramp_limits_acceleration():
    params = RobotParams(wheel_ramp=True)
    pose, wheels, _ = step([0.0, 0.0, 0.0], [1.0, 0.0], params)
    assert np.allclose(wheels, [0.36, 0.36])  # 1.8 m/s^2 * 0.2 s
    assert pose[0] == pytest.approx(0.5 * 1.8 * 0.2**2)  # uniformly accelerated
    pose, wheels, _ = step(pose, [1.0, 0.0], params, wheels=wheels)
    assert np.allclose(wheels, [0.72, 0.72])


def test_inactive_robots_do_not_move():
    poses = np.zeros((2, 3))
    advance_robots(poses, np.zeros((2, 2)), np.ones((2, 2)), 0.2, RobotParams(), BODY, np.array([True, False]))
    assert poses[0, 0] > 0 and np.all(poses[1] == 0)


def test_invalid_params():
    with pytest.raises(ValueError, match="body_radius"):
        RobotParams(body_radius=0)
