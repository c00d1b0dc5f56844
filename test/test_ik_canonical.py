"""The standard DH table rebuilt from a 6R arm's axes (dh_kinematics.ik.canonical)."""

import math

import numpy as np
import pytest
from test_ik_geometric import (base_wrist_4_5, base_wrist_5_6, base_wrist_slanted, FAMILY_CODE,
                               kr5_elbow_reversed, kr5_flipped_wrist, kr5_modified,
                               ur3_mirrored, ur3_modified)

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import solve_ik, solve_ik_batch
from dh_kinematics.ik.families import family
from dh_kinematics.ik.route import closed_form_table, rebuilt_table, rounded_table, structure
from dh_kinematics.kernels import ik as _ak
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


@pytest.mark.parametrize('make', [kr5_modified, kr5_flipped_wrist, kr5_elbow_reversed,
                                  kr5_tilted, ur3_mirrored, ur3_modified,
                                  lambda: load_robot('puma560'), lambda: load_robot('ur5e')])
def test_the_rebuilt_table_has_the_robots_fk(make):
    """T_base FK of the rebuilt table at s_i q_i is the robot's FK at q (200 configurations)."""
    r = make()
    c = rebuilt_table(r)
    assert c is not None and not c.robot.modified and set(c.signs) <= {-1.0, 1.0}
    Q = np.random.default_rng(11).uniform(-math.pi, math.pi, (200, 6))
    got = c.T_base @ kin.end_pose(c.robot, Q * c.signs)
    assert np.abs(got - kin.end_pose(r, Q)).max() < 1e-12
    # frame 0 is the base itself where the base's z lies along axis 1 through its origin
    assert np.array_equal(c.T_base, np.eye(4)) == (make is not kr5_tilted)


@pytest.mark.parametrize('make', [base_wrist_4_5, base_wrist_5_6, base_wrist_slanted,
                                  lambda: load_robot('puma560'), kr5_tilted])
def test_the_table_read_from_the_end_has_the_inverse_fk(make):
    """The chain read from the end (reversed): T_base FK(s q') of its table is the robot's
    T_0_end^-1 at q = -q' reversed (200 configurations); the robot's own table is not changed.
    """
    r = make()
    c = rebuilt_table(r, reversed=True)
    assert c is not None and c.reversed and not c.robot.modified
    Q = np.random.default_rng(12).uniform(-math.pi, math.pi, (200, 6))
    got = c.T_base @ kin.end_pose(c.robot, Q * c.signs)
    want = np.linalg.inv(kin.end_pose(r, -Q[:, ::-1]))
    assert np.abs(got - want).max() < 1e-12
    assert rebuilt_table(r) is None or not rebuilt_table(r).reversed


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


def test_a_tilted_base_is_solved_in_the_rebuilt_tables_frame_0():
    """Axis 1 across the base's z: frame 0 of the rebuilt table is a frame on axis 1
    (T_base); targets are taken into it, the answers are the robot's joints.
    """
    r = kr5_tilted()
    assert structure(r) == 'spherical_wrist' and family('wrist_2_3_parallel').recognize(r)
    rng = np.random.default_rng(12)
    Q = rng.uniform(np.maximum(r.lower, -math.pi), np.minimum(r.upper, math.pi), (300, 6))
    T = kin.end_pose(r, Q)
    b = solve_ik_batch(r, T, seeds=Q + 0.01)
    assert b.success.all() and np.abs(b.q - Q).max() < 1e-9
    res = solve_ik(r, T[0], seed=Q[0] + 0.01)
    assert res.solver == 'analytic:spherical_wrist' and np.array_equal(res.q, b.q[0])


def test_the_plan_names_the_table_or_axes_its_kernel_reads():
    """The route chooses the source with the family: the robot's own table (the book's
    PUMA-type KR5), the table rebuilt from the axes (a tilted base), that table read from the
    end (the base_wrist families), the joint axes (a 7-DOF arm's free joint).
    """
    from dh_kinematics.ik.route import plan_of

    def source(r):
        plan = plan_of(r)
        return plan.family, _ak.SOURCES[plan.form.source]

    assert source(load_robot('kuka_kr5')) == ('spherical_wrist', 'table')
    assert source(kr5_tilted()) == ('spherical_wrist', 'rebuilt')
    assert source(base_wrist_4_5()) == ('base_wrist_4_5_parallel', 'reversed')
    assert source(base_wrist_5_6()) == ('base_wrist_5_6_intersecting', 'reversed')
    assert source(load_robot('iiwa14')) == ('wrist_1_2_intersecting', 'axes')


def _kr5_off_by(miss):
    """KR5 (its alpha_5 = -90 deg variant) with its first twist `miss` rad off -90 deg."""
    js = list(kr5_flipped_wrist().joints)
    j = js[0]
    js[0] = Joint(j.name, j.type, j.a, j.alpha + miss, j.d, j.theta, j.lower, j.upper,
                  j.frame)
    return Robot('near', 'standard', tuple(js))


def test_a_table_within_round_off_of_a_family_is_solved_on_the_rounded_table():
    """A twist 5e-12 rad off 90 deg (as a URDF's 10-digit angles leave) is not the family's
    ZYZ pattern to 1e-12, so the exact rebuilt table fits only its general form; rounded to
    the pattern it fits the ZYZ form, tried first (its FK 3e-12 from the robot's), and the
    DH-table kernel answers every target within that of it (checked with the robot's own
    FK): 300 targets, the generating joints among the solutions, the same set as the
    geometric kernel's. 1e-6 rad off (past SNAP_TOL) it is the general form's, on its own
    table; exact tables are never rounded.
    """
    near = _kr5_off_by(5e-12)
    assert rebuilt_table(near) is not None and rebuilt_table(near).deviation == 0.0
    # the exact table is the family's only in its general form (the wrist's twists 5e-12
    # off ZYZ); the ZYZ form, tried first, takes the rounded one
    fam = family('spherical_wrist')
    assert fam.recognize(rebuilt_table(near).robot)
    assert not all(ok for _, ok, _ in fam.fastest(rebuilt_table(near).robot))
    canon = closed_form_table(near)
    assert structure(near) == 'spherical_wrist' and canon is rounded_table(near)
    assert 1e-13 < canon.deviation < 1e-11
    assert abs(canon.robot.joints[0].alpha) == HP                # rounded
    rng = np.random.default_rng(4)
    lo, hi = np.maximum(near.lower, -np.pi), np.minimum(near.upper, np.pi)
    worst = 0.0
    for _ in range(300):
        q = rng.uniform(lo, hi)
        T = kin.end_pose(near, q)
        res = solve_ik(near, T, seed=q + 0.05)
        assert res.success and res.solver == 'analytic:spherical_wrist'
        for s in res.solutions:
            worst = max(worst, np.abs(kin.end_pose(near, s) - T).max())
        assert min(_wrapped(s, q) for s in res.solutions) < 1e-7
        geo = _ak.candidates(FAMILY_CODE['wrist_2_3_parallel'], _ak.SOURCE['axes'],
                             near.kernel_pack, T, q + 0.05)
        assert len(geo) == len(res.solutions)
    assert worst < 10 * canon.deviation
    far = _kr5_off_by(1e-6)
    assert structure(far) == 'spherical_wrist' and closed_form_table(far) is None
    for r in (kr5_flipped_wrist(), kr5_modified(), load_robot('puma560')):
        assert closed_form_table(r) is None or closed_form_table(r).deviation == 0.0
    assert rebuilt_table(load_robot('panda')) is None             # 7 joints
    assert rebuilt_table(load_robot('stanford_arm')) is None      # a prismatic joint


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
    each: the arm's DH-table family still solves them (own or rebuilt table), every solution
    passes the rewrite's own FK, the generating joints are among them.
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
