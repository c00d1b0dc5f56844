"""Kinematic constraints (dh_kinematics.ik.constraints) against hand-derived cases."""

import math

import numpy as np

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import solve_ik
from dh_kinematics.ik.constraints import (first_satisfying, OrientationConstraint,
                                          PositionConstraint, Region)
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms.homogeneous import (transform_from_rot_x, transform_from_rot_y,
                                                  transform_from_rot_z,
                                                  transform_from_translation)


def _at(p):
    return transform_from_translation(np.asarray(p, dtype=float))


def test_regions_contain_points_by_hand():
    box = Region('box', (0.2, 0.4, 0.6), _at([1, 0, 0]) @ transform_from_rot_z(math.pi / 2))
    # the box turned a quarter about z: its x (0.2 wide) lies along the base's y
    assert box.contains(np.array([1.0, 0.09, 0.0])) and not box.contains([1.0, 0.11, 0.0])
    assert box.contains(np.array([1.19, 0.0, 0.29])) and not box.contains([1.21, 0.0, 0.0])
    ball = Region('sphere', (0.5,), _at([0, 0, 1]))
    assert ball.contains(np.array([0.3, 0.4, 1.0])) and not ball.contains([0.3, 0.41, 1.0])
    can = Region('cylinder', (1.0, 0.1), transform_from_rot_x(math.pi / 2))   # axis along -y
    assert can.contains(np.array([0.06, 0.49, 0.07])) and not can.contains([0.0, 0.51, 0.0])
    assert not can.contains(np.array([0.08, 0.0, 0.08]))       # 0.113 from the axis


def test_orientation_errors_are_moveits_by_hand():
    """R_link = R_z(0.3) R_y(0.2) R_x(0.1) against the identity: MoveIt's intrinsic x-y-z
    angles of that rotation are (x, y, z) of R = R_x(a) R_y(b) R_z(c); taken as such, R =
    R_x(0.1) R_y(0.2) R_z(0.3) gives (0.1, 0.2, 0.3). A rotation vector of 0.3 about z gives
    (0, 0, 0.3). At pitch pi/2 the roll and yaw merge; above the z tolerance they count as yaw.
    """
    T_all = [np.eye(4), transform_from_rot_x(0.1) @ transform_from_rot_y(0.2)
             @ transform_from_rot_z(0.3)]
    c = OrientationConstraint('oc', 1, np.eye(3), (0.11, 0.21, 0.31))
    np.testing.assert_allclose(c.errors(T_all), [0.1, 0.2, 0.3], atol=1e-15)
    assert c.satisfied(T_all)
    assert not OrientationConstraint('oc', 1, np.eye(3), (0.11, 0.21, 0.29)).satisfied(T_all)
    T_z = [np.eye(4), transform_from_rot_z(0.3)]
    rv = OrientationConstraint('rv', 1, np.eye(3), (0.01, 0.01, 0.31), rotation_vector=True)
    np.testing.assert_allclose(rv.errors(T_z), [0.0, 0.0, 0.3], atol=1e-15)
    singular = [np.eye(4), transform_from_rot_y(math.pi / 2) @ transform_from_rot_z(0.4)]
    e = OrientationConstraint('s', 1, np.eye(3), (1.0, 2.0, 0.1)).errors(singular)
    np.testing.assert_allclose(e, [0.0, math.pi / 2, 0.4], atol=1e-12)
    # the desired rotation given in a frame turned about z: errors relative to it
    turned = OrientationConstraint('t', 1, np.eye(3), (1e-9, 1e-9, 1e-9),
                                   frame=lambda T_all: transform_from_rot_z(0.3))
    assert turned.satisfied(T_z)


def test_the_first_solution_meeting_the_constraints_is_picked():
    """UR5e: of a pose's 8 solutions, an elbow-frame box around the fourth's elbow picks the
    first solution whose elbow is there; a box nowhere near any elbow picks none, naming it.
    """
    r = load_robot('ur5e')
    q = np.array([0.4, -1.0, 1.3, -0.8, 1.2, 0.5])
    res = solve_ik(r, kin.end_pose(r, q), seed=q)
    S, within = res.solutions, res.within_limits
    assert len(S) == 8
    elbow = kin.forward_kinematics(r, S[3])[3][:3, 3]
    near = PositionConstraint('pc[0]', 3, np.zeros(3), (Region('sphere', (1e-6,), _at(elbow)),))
    k, why = first_satisfying(r, S, within, [near])
    assert why == '' and np.allclose(kin.forward_kinematics(r, S[k])[3][:3, 3], elbow)
    assert all(not near.satisfied(kin.forward_kinematics(r, s)) for s in S[:k])
    far = PositionConstraint('pc[1]', 3, np.zeros(3), (Region('box', (0.1, 0.1, 0.1),
                                                              _at([5, 5, 5])),))
    assert first_satisfying(r, S, within, [near, far]) == (None, 'no solution meets pc[1]')
    # each met by some solution, never together
    other = PositionConstraint('pc[2]', 3, np.zeros(3), (Region(
        'sphere', (1e-6,), _at(kin.forward_kinematics(r, S[0])[3][:3, 3])),))
    if not near.satisfied(kin.forward_kinematics(r, S[0])):
        assert first_satisfying(r, S, within, [near, other]) == (
            None, 'no solution meets pc[0] and pc[2] together')


def test_a_batch_of_configurations_is_decided_as_each_alone():
    """Frames (M, F, 4, 4) at once: the same answers as each configuration's frames alone, for
    a frame given by index, as a fixed pose and as a function, and the singular-pitch rule.
    """
    r = load_robot('ur5e')
    rng = np.random.default_rng(4)
    Q = rng.uniform(-math.pi, math.pi, (200, 6))
    T_all = kin.forward_kinematics(r, Q)
    T_ref = kin.forward_kinematics(r, Q[0])
    checks = [
        PositionConstraint('box', -1, np.array([0.0, 0.0, 0.1]),
                           (Region('box', (0.8, 0.8, 0.8), _at([0.3, 0.0, 0.4])),
                            Region('sphere', (0.3,), _at([-0.3, 0.2, 0.3])))),
        PositionConstraint('can', 3, np.zeros(3), (Region('cylinder', (0.6, 0.4),
                                                          transform_from_rot_x(0.5)),),
                           frame=_at([0.1, 0.0, 0.0])),
        OrientationConstraint('xyz', -1, T_ref[-1][:3, :3], (2.0, 1.0, 2.5), frame=2),
        OrientationConstraint('rv', -1, np.eye(3), (1.5, 1.5, 2.0), rotation_vector=True,
                              frame=lambda T: T[1]),
    ]
    for c in checks:
        batch = np.asarray(c.satisfied(T_all))
        alone = np.array([bool(c.satisfied(T)) for T in T_all])
        assert batch.shape == (200,) and (batch == alone).all(), c.name
        assert 10 < alone.sum() < 190, (c.name, alone.sum())     # both answers occur
    # exactly singular pitch (R_y(pi/2) R_z(c)): roll and yaw merge; |c| above the z
    # tolerance counts as yaw and fails it, below it as roll within the x tolerance
    c = rng.uniform(-math.pi, math.pi, 200)
    frames = np.stack([np.broadcast_to(np.eye(4), (200, 4, 4)),
                       transform_from_rot_y(math.pi / 2) @ transform_from_rot_z(c)], axis=1)
    pitch = OrientationConstraint('pitch', 1, np.eye(3), (2.0, 2.5, 0.3))
    batch = np.asarray(pitch.satisfied(frames))
    assert (batch == [bool(pitch.satisfied(T)) for T in frames]).all()
    np.testing.assert_array_equal(batch, np.abs(c) <= 0.3)
