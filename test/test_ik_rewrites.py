"""An arm written another way is the same arm: its closed form reads the joint axes.

Twist signs, theta offsets, a tilted base, Craig's convention, a joint turning about -z, a
twist a hair off 90 deg: the family is recognized from the axes at q = 0 and the answers are
the robot's own joint values, checked with the robot's own FK.
"""

import math

import numpy as np
import pytest
from test_ik_geometric import kr5_elbow_reversed, kr5_flipped_wrist, kr5_modified

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import solve_ik, solve_ik_batch
from dh_kinematics.ik.route import structure
from dh_kinematics.robot import Joint, Robot
from dh_kinematics.robot_yaml import load_robot

HP = math.pi / 2


def kr5_tilted():
    """KR5 in Craig's convention on a base tilted by alpha_0 = 90 deg (axis 1 along -y)."""
    js = list(kr5_modified().joints)
    js[0] = Joint(**{**js[0].__dict__, 'alpha': HP})
    r = kr5_modified()
    return Robot('kr5_tilted', 'modified', tuple(js), T_n_tool=r.T_n_tool,
                 tool_frame=r.tool_frame)


def test_a_reversed_axis_answers_in_the_robots_joints():
    """alpha_2 = 180 deg: joint 3 turns about -z_2; the answers are the robot's joint values
    (the generating ones among them, FK-checked with the robot's own table), single and batch
    alike.
    """
    r = kr5_elbow_reversed()
    assert structure(r) == 'wrist_2_3_parallel'
    q = np.array([0.3, -0.4, 1.1, 0.5, 0.7, -0.6])
    T = kin.end_pose(r, q)
    res = solve_ik(r, T, seed=q + 0.05)
    assert res.solver == 'analytic:wrist_2_3_parallel' and np.abs(res.q - q).max() < 1e-9
    b = solve_ik_batch(r, T[None], seeds=q + 0.05)
    assert b.success[0] and np.array_equal(b.q[0], res.q)


def test_a_tilted_base_is_solved_from_its_axes():
    """Axis 1 across the base's z: the same family on the axes; 300 targets, batch and
    single alike, each the generating joints.
    """
    r = kr5_tilted()
    assert structure(r) == 'wrist_2_3_parallel'
    rng = np.random.default_rng(12)
    Q = rng.uniform(np.maximum(r.lower, -math.pi), np.minimum(r.upper, math.pi), (300, 6))
    T = kin.end_pose(r, Q)
    b = solve_ik_batch(r, T, seeds=Q + 0.01)
    assert b.success.all() and np.abs(b.q - Q).max() < 1e-9
    res = solve_ik(r, T[0], seed=Q[0] + 0.01)
    assert res.solver == 'analytic:wrist_2_3_parallel' and np.array_equal(res.q, b.q[0])


def _kr5_off_by(miss):
    """KR5 (its alpha_5 = -90 deg variant) with its first twist `miss` rad off -90 deg."""
    js = list(kr5_flipped_wrist().joints)
    j = js[0]
    js[0] = Joint(j.name, j.type, j.a, j.alpha + miss, j.d, j.theta, j.lower, j.upper,
                  j.frame)
    return Robot('near', 'standard', tuple(js))


@pytest.mark.parametrize('miss', [5e-12, 1e-6])
def test_a_twist_off_90_deg_is_the_same_family_to_machine_precision(miss):
    """A first twist 5e-12 rad off 90 deg (as a URDF's 10-digit angles leave) or 1e-6 rad
    off: axes 2 and 3 are still parallel and 4, 5, 6 still meet, so wrist_2_3_parallel
    solves the robot's own axes, nothing rounded: 300 targets, every solution within 1e-12
    of its target by the robot's FK, the generating joints among them.
    """
    near = _kr5_off_by(miss)
    assert structure(near) == 'wrist_2_3_parallel'
    rng = np.random.default_rng(4)
    lo, hi = np.maximum(near.lower, -np.pi), np.minimum(near.upper, np.pi)
    worst = 0.0
    for _ in range(300):
        q = rng.uniform(lo, hi)
        T = kin.end_pose(near, q)
        res = solve_ik(near, T, seed=q + 0.05)
        assert res.success and res.solver == 'analytic:wrist_2_3_parallel'
        for s in res.solutions:
            worst = max(worst, np.abs(kin.end_pose(near, s) - T).max())
        assert min(_wrapped(s, q) for s in res.solutions) < 1e-7
    assert worst < 1e-12


def _wrapped(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi).max()


def _variant(rng, base):
    """A random rewrite of the same arm: each twist's sign, theta offsets of 0 / +-90 / 180
    deg (the joint's zero moved), standard or Craig's convention, a random tool.
    """
    js = []
    for j in base.joints:
        alpha = j.alpha * rng.choice([-1.0, 1.0]) if j.alpha != 0.0 else j.alpha
        js.append(Joint(j.name, j.type, j.a, alpha, j.d, float(rng.choice([0, HP, -HP, math.pi])),
                        j.lower, j.upper, j.frame))
    tool = np.eye(4)
    tool[:3, 3] = rng.uniform(-0.1, 0.1, 3)
    c, s = math.cos(0.3), math.sin(0.3)
    tool[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    r = Robot('variant', 'standard', tuple(js), T_n_tool=tool, tool_frame='tool')
    if rng.random() < 0.5:
        from dh_kinematics.urdf import robot_to_urdf
        from dh_kinematics.urdf_import import robot_from_urdf
        r = robot_from_urdf(robot_to_urdf(r), convention='modified')
    return r


@pytest.mark.parametrize('name', ['puma560', 'kuka_kr5', 'ur5e'])
def test_rewrites_of_an_arm_are_solved_by_its_closed_form(name):
    """20 random rewrites of each arm (twist signs, theta offsets, convention, tool), 30 poses
    each: the arm's family still solves them (from its axes, whatever the table), every
    solution passes the rewrite's own FK, the generating joints are among them.
    """
    rng = np.random.default_rng(sum(map(ord, name)))
    base = load_robot(name)
    want = structure(base)
    for _ in range(20):
        r = _variant(rng, base)
        assert structure(r) == want, r.joints
        lo, hi = np.maximum(r.lower, -math.pi), np.minimum(r.upper, math.pi)
        for q in rng.uniform(lo, hi, (30, 6)):
            T = kin.end_pose(r, q)
            res = solve_ik(r, T, seed=q + 0.02)
            assert res.solver == 'analytic:' + want and res.success
            P = kin.end_pose(r, res.solution_array)
            assert np.abs(P - T).max() < 1e-9
            d = res.solution_array - q
            d = (d + math.pi) % (2 * math.pi) - math.pi
            assert np.abs(d).max(axis=1).min() < 1e-7
