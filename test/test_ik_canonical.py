"""The standard DH table rebuilt from a 6R arm's axes (dh_kinematics.ik.canonical)."""

import math

import numpy as np
import pytest
from test_ik_geometric import (kr5_elbow_reversed, kr5_flipped_wrist, kr5_modified,
                               ur3_mirrored, ur3_modified)

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import solve_ik, solve_ik_batch
from dh_kinematics.ik.analytic import rebuilt_table, structure
from dh_kinematics.robot import Joint, Robot
from dh_kinematics.robot_yaml import load_robot

HP = math.pi / 2


@pytest.mark.parametrize('make', [kr5_modified, kr5_flipped_wrist, kr5_elbow_reversed,
                                  ur3_mirrored, ur3_modified, lambda: load_robot('puma560'),
                                  lambda: load_robot('ur5e')])
def test_the_rebuilt_table_has_the_robots_fk(make):
    """FK of the rebuilt table at s_i q_i is the robot's FK at q (200 configurations)."""
    r = make()
    c = rebuilt_table(r)
    assert c is not None and not c.robot.modified and set(c.signs) <= {-1.0, 1.0}
    Q = np.random.default_rng(11).uniform(-math.pi, math.pi, (200, 6))
    assert np.abs(kin.end_pose(c.robot, Q * c.signs) - kin.end_pose(r, Q)).max() < 1e-12


def test_a_reversed_axis_is_a_negative_sign_and_answers_in_the_robots_joints():
    """alpha_2 = 180 deg: joint 3 turns about -z_2 of the rebuilt table (sign -1); the
    answers are the robot's joint values (the generating ones among them, FK-checked with
    the robot's own table), single and batch alike.
    """
    r = kr5_elbow_reversed()
    assert rebuilt_table(r).signs.tolist() == [1, 1, -1, 1, 1, 1]
    assert structure(r) == 'spherical_wrist'
    q = np.array([0.3, -0.4, 1.1, 0.5, 0.7, -0.6])
    T = kin.end_pose(r, q)
    res = solve_ik(r, T, seed=q + 0.05)
    assert res.solver == 'analytic:spherical_wrist' and np.abs(res.q - q).max() < 1e-9
    b = solve_ik_batch(r, T[None], seeds=q + 0.05)
    assert b.success[0] and np.array_equal(b.q[0], res.q)


def test_arms_without_a_standard_table_from_their_base_keep_the_geometric_kernels():
    """A base whose z is across axis 1 (Craig alpha_0 = 90 deg), or a near-miss of the
    families' twists (the rebuilt table within 1e-11 of 90 deg, not within the DH-table
    families' 1e-12), stays with the kernels that read the axes.
    """
    js = list(kr5_modified().joints)
    j = js[0]
    js[0] = Joint(j.name, j.type, j.a, HP, j.d, j.theta, j.lower, j.upper, j.frame)
    tilted = Robot('tilted', 'modified', tuple(js))
    assert rebuilt_table(tilted) is None and structure(tilted) == 'wrist_2_3_parallel'
    js = list(kr5_flipped_wrist().joints)
    j = js[0]
    js[0] = Joint(j.name, j.type, j.a, j.alpha + 5e-12, j.d, j.theta, j.lower, j.upper,
                  j.frame)
    near = Robot('near', 'standard', tuple(js))
    assert rebuilt_table(near) is not None and structure(near) == 'wrist_2_3_parallel'
    assert rebuilt_table(load_robot('panda')) is None             # 7 joints
    assert rebuilt_table(load_robot('stanford_arm')) is None      # a prismatic joint
