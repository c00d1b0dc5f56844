"""Geometric closed forms (issue 16) on real arms' public DH tables, cross-checked with EAIK.

Tables are written out here from robotics-toolbox-python 1.1 (``roboticstoolbox/models/DH``:
KR5.py, IRB140.py, UR3.py, Stanford.py, Cobra600.py; P. Corke, the models' own sources cited
there), with their own sign conventions and offsets. For each: the family is recognised from
the axes, 2,000 random configurations give solution sets that contain the generating joints,
every solution passes FK, and every solution EAIK (an independent subproblem solver, PyPI
``eaik``, test-only) finds within the limits is one of ours. Singular configurations and
near-miss tables are checked with FK.
"""

import math

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.geometry import GEOMETRY_TOL
from dh_kinematics.ik import solve_ik
from dh_kinematics.ik.families import FAMILIES
from dh_kinematics.ik.route import explain, plan_of, structure
from dh_kinematics.kernels import ik as _ak
from dh_kinematics.robot import Joint, Robot
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.urdf import robot_to_urdf
from dh_kinematics.urdf_import import robot_from_urdf

HP = math.pi / 2
DEG = math.pi / 180


def _robot(name, rows, limits, kinds=None, convention='standard'):
    """Rows (a, alpha, d, theta offset); limits (lower, upper) per joint."""
    joints = []
    for i, ((a, alpha, d, theta), (lo, hi)) in enumerate(zip(rows, limits)):
        kind = 'revolute' if kinds is None else kinds[i]
        joints.append(Joint(f'joint{i + 1}', kind, a, alpha, d, theta, lo, hi, f'link{i + 1}'))
    return Robot(name, convention, tuple(joints))


def kuka_kr5():
    """KUKA KR5 (RTB KR5.py): alpha_6 = 180 deg, d_4 and d_6 negative."""
    return _robot('kuka_kr5', [(0.18, -HP, 0.4, 0), (0.6, 0, 0, 0), (0.12, HP, 0, 0),
                               (0, -HP, -0.62, 0), (0, HP, 0, 0), (0, math.pi, -0.115, 0)],
                  [(-155 * DEG, 155 * DEG), (-180 * DEG, 65 * DEG), (-15 * DEG, 158 * DEG),
                   (-350 * DEG, 350 * DEG), (-130 * DEG, 130 * DEG), (-350 * DEG, 350 * DEG)])


def kr5_flipped_wrist():
    """KR5 with alpha_5 = -90 deg (axis 6 opposite axis 4 at q = 0) and joint 5 free to +-180
    deg, so that both wrist singularities (q_5 = 0 and q_5 = 180 deg) are reachable.
    """
    r = kuka_kr5()
    js = list(r.joints)
    js[4] = Joint('joint5', 'revolute', 0, -HP, 0, 0, -math.pi, math.pi, 'link5')
    return Robot('kr5_flipped_wrist', 'standard', tuple(js))


def kr5_slanted_wrist():
    """KR5 whose wrist axes meet at 60 deg (alpha_4 = -60, alpha_5 = 60 deg; hand-made from
    the KR5): a spherical wrist not in ZYZ form (the general wrist), singular at
    q_5 = 0 (axis 6 along axis 4).
    """
    r = kuka_kr5()
    js = list(r.joints)
    js[3] = Joint('joint4', 'revolute', 0, -60 * DEG, -0.62, 0, -350 * DEG, 350 * DEG, 'link4')
    js[4] = Joint('joint5', 'revolute', 0, 60 * DEG, 0, 0, -math.pi, math.pi, 'link5')
    return Robot('kr5_slanted_wrist', 'standard', tuple(js))


def kr5_uneven_wrist():
    """KR5 whose wrist twists are alpha_4 = -60, alpha_5 = 75 deg (hand-made): the general
    wrist without alpha_5 = -alpha_4 (its theta_6 from its own atan2), singular nowhere.
    """
    js = list(kr5_slanted_wrist().joints)
    js[4] = Joint(**{**js[4].__dict__, 'alpha': 75 * DEG})
    return Robot('kr5_uneven_wrist', 'standard', tuple(js))


def ur3_shoulder_offset():
    """UR3 (RTB UR3.py) with a 5 cm shoulder offset a_1 (hand-made: axes 1 and 2 do not
    meet), solved by the UR kernel, whose theta_1 does not depend on a_1.
    """
    js = list(ur3().joints)
    js[0] = Joint(**{**js[0].__dict__, 'a': 0.05})
    return Robot('ur3_shoulder_offset', 'standard', tuple(js))


def ur3_slanted():
    """UR3 with axis 2 at 75 deg to axis 1, axis 5 at 60 deg to axis 4, axes 4 and 5 3 cm
    apart and a 2 cm d_2 (hand-made): the ur kernel's general form.
    """
    js = list(ur3().joints)
    js[0] = Joint(**{**js[0].__dict__, 'alpha': 75 * DEG})
    js[1] = Joint(**{**js[1].__dict__, 'd': 0.02})
    js[3] = Joint(**{**js[3].__dict__, 'alpha': 60 * DEG, 'a': 0.03})
    return Robot('ur3_slanted', 'standard', tuple(js))


def kr5_skewed():
    """KR5 with axis 2 at 60 deg to axis 1 and axis 4 at 75 deg to axis 3 (hand-made):
    wrist_2_3_parallel with twists alpha_1, alpha_3 other than +-90 deg.
    """
    js = list(kuka_kr5().joints)
    js[0] = Joint(**{**js[0].__dict__, 'alpha': -60 * DEG})
    js[2] = Joint(**{**js[2].__dict__, 'alpha': 75 * DEG})
    return Robot('kr5_skewed', 'standard', tuple(js))


def abb_irb140():
    """ABB IRB 140 (RTB IRB140.py)."""
    return _robot('abb_irb140', [(0.07, -HP, 0.352, 0), (0.36, 0, 0, 0), (0, -HP, 0, 0),
                                 (0, HP, 0.38, 0), (0, -HP, 0, 0), (0, 0, 0.065, 0)],
                  [(-180 * DEG, 180 * DEG), (-100 * DEG, 100 * DEG), (-220 * DEG, 60 * DEG),
                   (-200 * DEG, 200 * DEG), (-120 * DEG, 120 * DEG), (-400 * DEG, 400 * DEG)])


def ur3():
    """Universal Robots UR3 (RTB UR3.py), with the theta offsets some drivers use."""
    return _robot('ur3', [(0, HP, 0.1519, 0), (-0.24365, 0, 0, -HP), (-0.21325, 0, 0, 0),
                          (0, HP, 0.11235, -HP), (0, -HP, 0.08535, 0), (0, 0, 0.0819, 0)],
                  [(-2 * math.pi, 2 * math.pi)] * 6)


def ur3_mirrored():
    """UR3 written with every twist of the other sign (a convention some tables use)."""
    r = ur3()
    return Robot('ur3_mirrored', 'standard', tuple(Joint(
        j.name, j.type, j.a, -j.alpha, j.d, j.theta, j.lower, j.upper, j.frame)
        for j in r.joints))


def stanford_rtb():
    """Stanford arm as RTB models it (Stanford.py): prismatic joint 3 with a_3 = 0.0203 m and
    theta_3 = -90 deg (an R R P arm with offsets: axes 1 and 2 meet, 4, 5, 6 meet).
    """
    return _robot('stanford_rtb', [(0, -HP, 0.412, 0), (0, HP, 0.154, 0), (0.0203, 0, 0, -HP),
                                   (0, -HP, 0, 0), (0, HP, 0, 0), (0, 0, 0, 0)],
                  [(-170 * DEG, 170 * DEG), (-170 * DEG, 170 * DEG), (0.3048, 1.27),
                   (-170 * DEG, 170 * DEG), (-90 * DEG, 90 * DEG), (-170 * DEG, 170 * DEG)],
                  kinds=['revolute', 'revolute', 'prismatic', 'revolute', 'revolute',
                         'revolute'])


def kr5_elbow_reversed():
    """KR5 with alpha_2 = 180 deg: axis 3 points against axis 2, so joint 3 turns the other
    way about z_2 (its axis h_3 = -h_2).
    """
    js = list(kuka_kr5().joints)
    j = js[1]
    js[1] = Joint(j.name, j.type, j.a, math.pi, j.d, j.theta, j.lower, j.upper, j.frame)
    return Robot('kr5_elbow_reversed', 'standard', tuple(js))


def ur3_flange():
    """UR3 whose last link carries the flange: alpha_6 = 180 deg and a_6 = 0.03 m."""
    js = list(ur3().joints)
    j = js[5]
    js[5] = Joint(j.name, j.type, 0.03, math.pi, j.d, j.theta, j.lower, j.upper, j.frame)
    return Robot('ur3_flange', 'standard', tuple(js))


def cobra600():
    """Adept Cobra 600 SCARA (RTB Cobra600.py)."""
    return _robot('cobra600', [(0.325, 0, 0.387, 0), (0.275, math.pi, 0, 0), (0, 0, 0, 0),
                               (0, 0, 0, 0)],
                  [(-50 * DEG, 50 * DEG), (-88 * DEG, 88 * DEG), (0, 0.21),
                   (-math.pi, math.pi)], kinds=['revolute', 'revolute', 'prismatic', 'revolute'])


def shoulder_arm():
    """Axes 1 and 2 meeting at the shoulder, joint 3 revolute with a 0.5 m link, a spherical
    wrist (hand-made: the Stanford arm's layout with joint 3 revolute).
    """
    return _robot('shoulder_arm', [(0, -HP, 0.4, 0), (0, HP, 0.15, 0), (0.5, HP, 0, 0),
                                   (0, -HP, 0.4, 0), (0, HP, 0, 0), (0, 0, 0.1, 0)],
                  [(-math.pi, math.pi)] * 6)


def shoulder_slanted():
    """shoulder_arm with axis 3 at 60 deg to axis 2, axis 4 at 75 deg to axis 3, offsets
    a_2, d_3 and a wrist whose axes meet at 60 deg (hand-made): the general forms.
    """
    return _robot('shoulder_slanted', [(0, -HP, 0.4, 0), (0.1, 60 * DEG, 0.15, 0.2),
                                       (0.5, -75 * DEG, 0.05, 0), (0, -60 * DEG, 0.4, 0),
                                       (0, 60 * DEG, 0, 0), (0, 0, 0.1, 0)],
                  [(-math.pi, math.pi)] * 6)


def base_wrist_4_5():
    """Axes 1, 2, 3 meeting (a spherical shoulder) and axes 4 || 5 (hand-made):
    wrist_2_3_parallel read from the end.
    """
    return _robot('base_wrist_4_5', [(0, -HP, 0.4, 0), (0, HP, 0, 0), (0, -HP, 0.3, 0),
                                     (0.5, 0, 0, 0), (0.4, HP, 0, 0), (0, 0, 0.1, 0)],
                  [(-math.pi, math.pi)] * 6)


def base_wrist_5_6():
    """Axes 1, 2, 3 meeting and axes 5 and 6 meeting (hand-made): wrist_1_2_intersecting
    read from the end.
    """
    return _robot('base_wrist_5_6', [(0, -HP, 0.4, 0), (0, HP, 0, 0), (0, -HP, 0.3, 0),
                                     (0.3, HP, 0.2, 0), (0, -HP, 0.1, 0), (0, 0, 0.1, 0)],
                  [(-math.pi, math.pi)] * 6)


def base_wrist_slanted():
    """base_wrist_5_6 with its shoulder axes meeting at 60 and 75 deg and axis 5 at 50 deg
    to axis 4 (hand-made).
    """
    return _robot('base_wrist_slanted', [(0, -60 * DEG, 0.4, 0), (0, 75 * DEG, 0, 0.3),
                                         (0, -HP, 0.3, 0), (0.3, 50 * DEG, 0.2, 0),
                                         (0, -HP, 0.1, 0), (0, 0, 0.1, 0)],
                  [(-math.pi, math.pi)] * 6)


def modified(robot):
    """The same arm in Craig's convention (through our URDF export and import)."""
    return robot_from_urdf(robot_to_urdf(robot), convention='modified')


def kr5_modified():
    """KR5 in Craig's convention."""
    return modified(kuka_kr5())


def ur3_modified():
    """UR3 in Craig's convention."""
    return modified(ur3())


# every family reads the joint axes at q = 0, whatever the table's convention, signs, offsets
ARMS = [
    (kuka_kr5, 'wrist_2_3_parallel'),           # alpha_6 = 180 deg: part of the end frame
    (ur3_flange, 'three_parallel'),             # a flange (a_6, alpha_6) on the last link
    (kr5_flipped_wrist, 'wrist_2_3_parallel'),  # other twist signs
    (kr5_elbow_reversed, 'wrist_2_3_parallel'),  # joint 3 turning about -z_2
    (abb_irb140, 'wrist_2_3_parallel'),
    (ur3, 'three_parallel'),
    (ur3_shoulder_offset, 'three_parallel'),
    (ur3_slanted, 'three_parallel'),            # twisted axes 1, 4 and 5
    (ur3_mirrored, 'three_parallel'),           # other twist signs
    (stanford_rtb, 'wrist_1_2_intersecting'),
    (kr5_slanted_wrist, 'wrist_2_3_parallel'),  # its general wrist
    (kr5_uneven_wrist, 'wrist_2_3_parallel'),   # the general wrist, alpha_5 != -alpha_4
    (kr5_skewed, 'wrist_2_3_parallel'),
    (cobra600, 'scara'),
    (kr5_modified, 'wrist_2_3_parallel'),       # Craig's convention
    (ur3_modified, 'three_parallel'),           # Craig's convention
    (shoulder_arm, 'wrist_1_2_intersecting'),
    (shoulder_slanted, 'wrist_1_2_intersecting'),
    (base_wrist_4_5, 'base_wrist_4_5_parallel'),   # the chain read from the end
    (base_wrist_5_6, 'base_wrist_5_6_intersecting'),
    (base_wrist_slanted, 'base_wrist_5_6_intersecting'),
]


FAMILY_CODE = {f.name: f.code for f in FAMILIES}


def _wrapped(robot, a, b):
    d = np.asarray(a) - np.asarray(b)
    return np.abs(np.where(robot.is_prismatic, d, (d + np.pi) % (2 * np.pi) - np.pi)).max()


def _pose_error(robot, q, T):
    P = kin.end_pose(robot, q)
    rot = np.linalg.norm(P[:3, :3] - T[:3, :3])
    return max(float(np.linalg.norm(P[:3, 3] - T[:3, 3])), float(rot))


def _assert_solutions(r, solutions, T, q):
    """Every solution reaches T (FK to 1e-9) and the generating joints q are among them."""
    for s in solutions:
        assert _pose_error(r, s, T) < 1e-9
    assert min(_wrapped(r, s, q) for s in solutions) < 1e-7


def _eaik(robot):
    """EAIK's model of a standard-DH, all-revolute, tool-less table, or None."""
    eaik = pytest.importorskip('eaik.IK_DH')
    if robot.modified or robot.is_prismatic.any() or robot.T_n_tool is not None:
        return None
    js = robot.joints
    return eaik.DhRobot(np.array([j.alpha for j in js]), np.array([j.a for j in js]),
                        np.array([j.d for j in js]))


@pytest.mark.parametrize('make,family', ARMS)
def test_real_arms_are_recognised_and_every_solution_is_found(make, family):
    r = make()
    assert structure(r) == family, explain(r)
    theta = np.array([0.0 if j.is_prismatic else j.theta for j in r.joints])
    bot = _eaik(r)
    rng = np.random.default_rng(16)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    eaik_checked = 0
    for _ in range(2000):
        q = rng.uniform(lo, hi)
        T = kin.end_pose(r, q)
        res = solve_ik(r, T, seed=rng.uniform(lo, hi))
        assert res.solver == 'analytic:' + family
        assert res.success, res.message
        sols = res.solutions
        _assert_solutions(r, sols, T, q)          # no solution of ours fails FK
        if bot is not None:
            found = bot.IK(T)
            for qe, ls in zip(np.atleast_2d(found.Q), found.is_LS):
                if ls:
                    continue
                qo = np.asarray(qe) - theta             # EAIK's angle is theta_i itself
                if not r.within_limits(qo) and not r.within_limits(
                        (qo + np.pi) % (2 * np.pi) - np.pi):
                    continue
                if _pose_error(r, qo, T) > 1e-7:        # EAIK does not check its answers
                    continue
                assert min(_wrapped(r, s, qo) for s in sols) < 1e-6, (q, qo)
                eaik_checked += 1
    if bot is not None:
        assert eaik_checked > 2000


def _stretched(r, folded=False):
    """q_3 with the wrist centre farthest from (or nearest to) the shoulder point.

    In frame 2, that point is w = (a_2, d_2 sin alpha_2, d_2 cos alpha_2) from o_2 and the
    centre is R_z(theta_3) v, v = (a_3, -d_4 sin alpha_3, d_3 + d_4 cos alpha_3) (eq. 3.10):
    farthest where R_z(theta_3) v's part across z_2 lies along w's.
    """
    (a2, al2, d2), (a3, al3, d3), d4 = [(j.a, j.alpha, j.d) for j in r.joints[1:3]] + \
        [r.joints[3].d]
    t = math.atan2(d2 * math.sin(al2), a2) - math.atan2(-d4 * math.sin(al3), a3)
    return t + (math.pi if folded else 0.0) - r.joints[2].theta


# shoulder_arm (a_2 = 0, alpha_2 = 90 deg, d_3 = 0): the centre less the shoulder point is
# R_z(q1) R_x(-90 deg) R_z(q2) q, q = (u_x, 0, 0.15 + u_y), u = R_z(q3) (0.5, -0.4, 0); its
# stretched and folded arms put the centre on axis 2 (u_x = 0), and q_z = 0 with q2 = 90 deg
# puts it on axis 1
_OVER_AXIS_1 = math.asin(-0.15 / math.hypot(0.5, 0.4)) - math.atan2(-0.4, 0.5)


@pytest.mark.parametrize('make,q', [
    (shoulder_arm, [0.3, 0.5, 0.6, 0.4, 0.0, -0.2]),                  # wrist: q5 = 0
    (shoulder_arm, [0.3, 0.5, 0.6, 0.4, math.pi, -0.2]),              # q5 = 180 deg
    (shoulder_arm, [0.3, 0.5, 'stretched', 0.4, 0.7, -0.2]),          # also on axis 2
    (shoulder_arm, [0.3, 0.5, 'folded', 0.4, 0.7, -0.2]),             # also on axis 2
    (shoulder_arm, [0.3, HP, _OVER_AXIS_1, 0.4, 0.7, -0.2]),          # centre on axis 1
    (shoulder_slanted, [0.3, 0.5, 0.6, 0.4, 0.0, -0.2]),              # general wrist, q5 = 0
    (shoulder_slanted, [0.3, 0.5, 'stretched', 0.4, 0.7, -0.2]),
    (shoulder_slanted, [0.3, 0.5, 'folded', 0.4, 0.7, -0.2]),
])
def test_the_shoulder_kernels_singular_configurations(make, q):
    """Singular configurations of wrist_1_2_intersecting (the wrist, the centre on axis 1 or
    2): every answer and every candidate passes FK.
    """
    r = make()
    if isinstance(q[2], str):
        q = q[:2] + [_stretched(r, q[2] == 'folded')] + q[3:]
    T = kin.end_pose(r, q)
    res = solve_ik(r, T, seed=np.asarray(q) + 0.05)
    assert res.success and res.solver == 'analytic:wrist_1_2_intersecting', res.message
    for s in res.solutions:
        assert _pose_error(r, s, T) < 1e-9
    assert _pose_error(r, res.q, T) < 1e-9
    raw = _ak.candidates(FAMILY_CODE['wrist_1_2_intersecting'], r.kernel_pack, T,
                         np.asarray(q) + 0.05)
    assert len(raw) and all(_pose_error(r, s, T) < 1e-9 for s in raw)


@pytest.mark.parametrize('make,family,q', [
    (kuka_kr5, 'wrist_2_3_parallel', [0.3, -0.5, 0.8, 0.4, 0.0, -0.2]),          # wrist: q5 = 0
    (kr5_flipped_wrist, 'wrist_2_3_parallel', [0.3, -0.5, 0.8, 0.4, 0.0, -0.2]),
    (kr5_flipped_wrist, 'wrist_2_3_parallel', [0.3, -0.5, 0.8, 0.4, math.pi, -0.2]),
    (abb_irb140, 'wrist_2_3_parallel', [0.2, 0.3, -0.6, 1.0, 0.0, 0.5]),         # wrist
    (lambda: modified(abb_irb140()), 'wrist_2_3_parallel', [0.2, 0.0, -HP, 0.4, 0.7, 0.1]),
    (ur3_mirrored, 'three_parallel', [0.3, -1.0, 0.9, 0.2, 0.0, 0.4]),        # axes 4, 6 aligned
    (ur3_mirrored, 'three_parallel', [0.3, -1.0, 0.0, 0.2, 0.6, 0.4]),        # elbow stretched
    (ur3_slanted, 'three_parallel', [0.3, -1.0, 0.0, 0.2, 0.6, 0.4]),         # elbow stretched
    (ur3_slanted, 'three_parallel', [0.3, -1.0, 0.9, 0.2, 0.0, 0.4]),         # q_5 = 0
    (lambda: ur3_offset_wrist(), 'three_parallel', [0.3, -1.0, 0.9, 0.2, 0.0, 0.4]),  # q_6 free
    (stanford_rtb, 'wrist_1_2_intersecting', [0.4, 0.5, 0.6, 0.3, 0.0, 0.2]),  # wrist
    (cobra600, 'scara', [0.3, 0.0, 0.1, 0.5]),                                # arm stretched
    (kr5_slanted_wrist, 'wrist_2_3_parallel', [0.3, -0.5, 0.8, 0.4, 0.0, -0.2]),      # wrist
    (kr5_slanted_wrist, 'wrist_2_3_parallel', [0.3, -0.5, 0.8, 0.4, 1e-5, -0.2]),     # near it
])
def test_singular_configurations_are_solved_with_fk_checked_answers(make, family, q):
    r = make()
    assert structure(r) == family
    T = kin.end_pose(r, q)
    res = solve_ik(r, T, seed=np.asarray(q) + 0.05)
    assert res.success and res.solver == 'analytic:' + family, res.message
    for s in res.solutions:
        assert _pose_error(r, s, T) < 1e-9
    # at a wrist singularity q4 and q6 trade off; the seed's q4 is kept
    assert _pose_error(r, res.q, T) < 1e-9


@pytest.mark.parametrize('make', [kuka_kr5, kr5_slanted_wrist])
@pytest.mark.parametrize('q5', [1e-3, 1e-5, 1e-7, 1e-9, 1e-11])
def test_the_geometric_wrist_keeps_its_digits_near_its_singularity(make, q5):
    """Near q_5 = 0 the Euler-type angles q_4 and q_6 each lose digits (as 1 / sin q_5); q_6
    is taken from the rotation q_4 and q_5 leave, so that the pose keeps them: every candidate
    of the geometric kernel (the ZYZ wrist of the KR5, the 60 deg wrist) within 1e-13 of the
    target, the generating joints' q_4 + q_6 among them.
    """
    r = make()
    q = np.array([0.3, -0.5, 0.8, 0.4, q5, -0.2])
    T = kin.end_pose(r, q)
    sols = _ak.candidates(FAMILY_CODE['wrist_2_3_parallel'], r.kernel_pack, T, q + 0.05)
    assert len(sols) >= 4
    assert max(_pose_error(r, s, T) for s in sols) < 1e-13

    def wrap(x):
        return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi

    near = min(sols, key=lambda s: np.abs(wrap(s[:3] - q[:3])).max() + abs(wrap(s[4] - q5)))
    assert abs(wrap(near[3] + near[5] - q[3] - q[5])) < 1e-12


@pytest.mark.parametrize('make', [kr5_slanted_wrist, shoulder_slanted, kr5_uneven_wrist])
@pytest.mark.parametrize('q5', [1e-11, 1e-9, 1e-5, 0.3, 0.36, 0.45, 1.2, 2.5])
def test_the_general_wrist_keeps_its_digits(make, q5):
    """A 60 deg wrist (and one whose twists differ), read by SP4 for q_5 with its sine from
    1 -+ u_z (which keeps its digits near the singular directions) and q_6 taking up q_4's
    error: every candidate within 1e-13 of the target, the generating joints among them
    (where q_5 is not near 0, where only q_4 + q_6 is fixed).
    """
    r = make()
    q = np.array([0.3, -0.5, 0.8, 0.4, q5, -0.2])
    T = kin.end_pose(r, q)
    sols = _ak.candidates(*plan_of(r).form[:2], T, q + 0.05)
    assert len(sols) >= 4
    assert max(_pose_error(r, s, T) for s in sols) < 1e-13
    if q5 > 0.1:
        assert min(_wrapped(r, s, q) for s in sols) < 1e-12


def ur3_offset_wrist():
    """UR3 with axes 4 and 5 3 cm apart and alpha_5 = +90 deg (hand-made): ur's general
    form, axis 6 along the parallel axes at q_5 = 0.
    """
    js = [Joint(**{**j.__dict__, **({'a': 0.03} if i == 3 else {'alpha': HP} if i == 4
                                    else {})}) for i, j in enumerate(ur3().joints)]
    return Robot('ur3_offset_wrist', 'standard', tuple(js))


@pytest.mark.parametrize('make', [lambda: load_robot('ur5e'), ur3_offset_wrist, ur3_slanted])
@pytest.mark.parametrize('q5', [1e-9, 1e-7, 1e-5, math.pi - 1e-8])
def test_the_ur_kernel_keeps_its_digits_near_its_wrist_singularity(make, q5):
    """q_5's sine from the parts of R_G^T R_1 h across h_6, not sqrt(1 - cos^2) (which moved
    q_5 by 1e-8 and the answers 1e-9 off their targets at q_5 = 1e-9): every solution within
    1e-13 of the target, on the UR table and with other twists.
    """
    r = make()
    assert structure(r) == 'three_parallel'
    q = np.array([0.3, -1.0, 0.9, 0.2, q5, 0.4])
    T = kin.end_pose(r, q)
    res = solve_ik(r, T, seed=q + 0.05)
    assert res.success and len(res.solutions) >= 4
    assert max(_pose_error(r, s, T) for s in res.solutions) < 1e-13


def no_offset():
    """A PUMA-like table without a shoulder offset (hand-made): its wrist centre can lie on
    axis 1 (upper arm up, forearm along axis 1 at q = (0, -90, 90, ...) deg).
    """
    rows = [(0, -HP, 0.4, 0), (0.6, 0, 0, 0), (0, HP, 0, 0), (0, -HP, 0.6, 0), (0, HP, 0, 0),
            (0, 0, 0.1, 0)]
    return _robot('no_offset', rows, [(-math.pi, math.pi)] * 6)


def test_a_shoulder_singular_target_over_axis_1():
    """Wrist centre on axis 1 (KR5 has a shoulder offset, IRB 140 too; a PUMA-like table
    without one puts the wrist centre on axis 1): q_1 is free (the seed's), the answers pass
    FK; in the table as written and in Craig's form, and every candidate too.
    """
    q = np.array([0.0, -HP, HP, 0.3, 0.5, 0.1])       # upper arm up, forearm along axis 1
    table = no_offset()
    for r in (table, modified(table)):
        assert structure(r) == 'wrist_2_3_parallel'
        T = kin.end_pose(r, q)
        res = solve_ik(r, T, seed=q + 0.1)
        assert res.success and res.solver == 'analytic:wrist_2_3_parallel'
        assert abs(res.q[0] - (q[0] + 0.1)) < 1e-12             # q_1 kept from the seed
        for s in res.solutions:
            assert _pose_error(r, s, T) < 1e-9
        sols = _ak.candidates(FAMILY_CODE['wrist_2_3_parallel'], r.kernel_pack, T, q + 0.1)
        assert len(sols) and all(_pose_error(r, s, T) < 1e-9 for s in sols)


@pytest.mark.parametrize('miss', [1e-12, 1e-8, 1e-6])
def test_near_miss_tables_are_solved_exactly_or_numerically_never_wrongly(miss):
    """A wrist whose axes pass `miss` apart (a_5 = miss): the family below GEOMETRY_TOL; above,
    the arm is near it: its ideal arm's answers polished on the real one; never a wrong pose.
    """
    rows = [(0.18, -HP, 0.4, 0), (0.6, 0, 0, 0), (0.12, HP, 0, 0),
            (0, -HP, -0.62, 0), (miss, HP, 0, 0), (0, math.pi, -0.115, 0)]
    r = _robot('near', rows, [(-math.pi, math.pi)] * 6)
    exact = miss < GEOMETRY_TOL
    assert structure(r) is not None
    assert (structure(r) == 'wrist_2_3_parallel' and plan_of(r).ideal is None) == exact
    assert (plan_of(r).ideal is None) == exact
    if not exact:
        assert 'passes' in dict(explain(r))['wrist_2_3_parallel']
        assert plan_of(r).solver == 'analytic:wrist_2_3_parallel+polish'
    rng = np.random.default_rng(int(-math.log10(miss)))
    for _ in range(50):
        q = rng.uniform(-2.5, 2.5, 6)
        T = kin.end_pose(r, q)
        res = solve_ik(r, T, seed=q + rng.normal(0, 0.3, 6), timeout=0.5)
        assert res.success and res.solver == plan_of(r).solver
        assert any(np.allclose(np.angle(np.exp(1j * (s - q))), 0.0, atol=1e-8)
                   for s in res.solutions)
        for s in res.solutions:
            assert _pose_error(r, s, T) < 1e-11


def test_cylindrical_and_cartesian_arms_place_the_end_point():
    """Spong Example 3.2's cylindrical arm (shipped) and a Cartesian P P P arm."""
    from dh_kinematics.robot_yaml import load_robot
    r = load_robot('spong_cylindrical')
    assert structure(r) == 'cylindrical'
    q = np.array([0.7, 0.4, 0.5])
    T = kin.end_pose(r, q)
    res = solve_ik(r, T, seed=np.zeros(3))
    assert res.success and res.solver == 'analytic:cylindrical'
    np.testing.assert_allclose(res.q, q, atol=1e-12)
    # position only: both radial directions reach the point (q_1 + pi with q_3 -> -q_3 lies
    # outside q_3's stroke [0.1, 0.8], so only the generating one is within the limits)
    res = solve_ik(r, T, seed=np.zeros(3), position_only=True)
    assert res.success and len(res.solutions) >= 1
    cart = _robot('cartesian', [(0, -HP, 0.3, 0), (0, -HP, 0, -HP), (0, 0, 0.1, 0)],
                  [(0.0, 1.0)] * 3, kinds=['prismatic'] * 3)
    assert structure(cart) == 'cartesian'
    q = np.array([0.2, 0.5, 0.7])
    T = kin.end_pose(cart, q)
    res = solve_ik(cart, T)
    assert res.success and res.solver == 'analytic:cartesian'
    np.testing.assert_allclose(res.q, q, atol=1e-12)


def test_check_says_which_axes_miss_and_by_how_much():
    from dh_kinematics.robot_yaml import load_robot
    why = dict(explain(load_robot('ur5e')))
    assert why['wrist_2_3_parallel'].startswith('needs axes 2, 3 parallel') or \
        'meet at one point' in why['wrist_2_3_parallel']
    assert 'm from the meeting point of 4 and 5' in why['wrist_1_2_intersecting']
    why = dict(explain(load_robot('panda')))
    assert why['wrist_2_3_parallel'] == 'needs 6 joints (has 7)'


def test_a_7_dof_arm_with_its_free_joint_held_has_every_solution():
    """KUKA iiwa 14 (shipped; standard DH from the manufacturer's dimensions): with joint 3
    held, axes 1, 2 meet at the shoulder and 5, 6, 7 at the wrist. 2,000 random
    configurations: the generating joints among the solutions at its q_3, all FK-checked,
    every in-limit EAIK solution (its ``fixed_axes``) among ours.
    """
    from dh_kinematics.ik.route import free_joint_structure
    from dh_kinematics.robot_yaml import load_robot
    eaik = pytest.importorskip('eaik.IK_DH')
    r = load_robot('iiwa14')
    assert structure(r) is None
    assert free_joint_structure(r) == (2, 'wrist_1_2_intersecting')
    js = r.joints
    T_tool_inv = np.linalg.inv(r.T_n_tool)
    rng = np.random.default_rng(7)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    checked = 0
    for _ in range(2000):
        q = rng.uniform(lo, hi)
        T = kin.end_pose(r, q)
        res = solve_ik(r, T, seed=rng.uniform(lo, hi), free_value=q[2])
        assert res.success and res.solver == 'analytic:wrist_1_2_intersecting'
        for s in res.solutions:
            assert abs((s[2] - q[2] + np.pi) % (2 * np.pi) - np.pi) < 1e-12   # held
        _assert_solutions(r, res.solutions, T, q)
        bot = eaik.DhRobot(np.array([j.alpha for j in js]), np.array([j.a for j in js]),
                           np.array([j.d for j in js]), fixed_axes=[(2, float(q[2]))])
        found = bot.IK(T @ T_tool_inv)
        for qe, ls in zip(np.atleast_2d(found.Q), found.is_LS):
            qe = (np.asarray(qe) + np.pi) % (2 * np.pi) - np.pi
            if ls or not r.within_limits(qe) or _pose_error(r, qe, T) > 1e-7:
                continue
            assert min(_wrapped(r, s, qe) for s in res.solutions) < 1e-6
            checked += 1
    assert checked > 2000


def test_a_7_dof_arm_without_a_free_value_searches_its_free_joint():
    from dh_kinematics.robot_yaml import load_robot
    r = load_robot('iiwa14')
    rng = np.random.default_rng(8)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    for _ in range(200):
        q = rng.uniform(lo, hi)
        T = kin.end_pose(r, q)
        res = solve_ik(r, T, seed=q + rng.normal(0, 0.2, 7))
        assert res.success
        assert _pose_error(r, res.q, T) < 1e-9 and r.within_limits(res.q)
    with pytest.raises(ValueError, match='free_value: 3.0 is outside the limits of '
                                         'iiwa_joint_3'):
        solve_ik(r, T, free_value=3.0)
    with pytest.raises(ValueError, match='free_value: ur5e has no free joint'):
        solve_ik(load_robot('ur5e'), np.eye(4), free_value=0.1)


def test_the_panda_has_a_closed_form_with_joint_7_held():
    """Franka Panda (shipped, Craig's table from Franka's documentation): with joint 7 held,
    axes 1, 2, 3 meet at the shoulder and axes 5 and 6 meet (base_wrist_5_6_intersecting, the
    family read from the end). 2,000 configurations: the generating joints among the
    solutions, every solution FK-checked; the search without a value solves them all.
    """
    from dh_kinematics.ik.route import free_joint_structure
    from dh_kinematics.robot_yaml import load_robot
    r = load_robot('panda')
    assert free_joint_structure(r) == (6, 'base_wrist_5_6_intersecting')
    rng = np.random.default_rng(9)
    for k in range(2000):
        q = rng.uniform(r.lower, r.upper)
        T = kin.end_pose(r, q)
        res = solve_ik(r, T, free_value=q[6])
        assert res.success and res.solver == 'analytic:base_wrist_5_6_intersecting'
        _assert_solutions(r, res.solutions, T, q)
        if k < 200:
            found = solve_ik(r, T, seed=q + rng.normal(0, 0.2, 7))
            assert found.success and _pose_error(r, found.q, T) < 1e-9


def _rot_x_z(alpha, theta):
    """R = Rot_x(alpha) Rot_z(theta): a modified (Craig) DH row's rotation."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0.0], [ca * st, ca * ct, -sa], [sa * st, sa * ct, ca]])


def _he_liu_panda(r, T, q7):
    """The Panda's solutions with q_7 held by He & Liu's geometric steps (ICCMA 2021, Sec. III,
    the flange as end frame), an oracle apart from the families: the points S (axes 1-3 meet),
    W (axes 5, 6 meet), the elbow's triangle for q_4, the projection of S - W on axis 5 for
    q_6, and the point P where axes 3 and 5 meet for q_1, q_2, q_3, q_5. Their four branches
    (one q_4 of the triangle's two) within the limits; None near q_2 = 0 (axis 3 vertical)."""
    j = r.joints
    d1, d3, d5, a3, a4, a6 = j[0].d, j[2].d, j[4].d, j[3].a, abs(j[4].a), j[6].a
    R_e, z_e = T[:3, :3], T[:3, 2]
    p7 = T[:3, 3] - r.T_n_tool[2, 3] * z_e
    x6 = R_e @ np.array([math.cos(q7), -math.sin(q7), 0.0])
    W = p7 - a6 * x6
    S = np.array([0.0, 0.0, d1])
    v = W - S
    L26, L24, L46 = np.linalg.norm(v), math.hypot(d3, a3), math.hypot(d5, a4)
    t246 = math.acos((L24 ** 2 + L46 ** 2 - L26 ** 2) / (2 * L24 * L46))
    t342, tH46, t46H = math.atan2(d3, a3), math.atan2(d5, a4), math.atan2(a4, d5)
    q4 = t246 + tH46 + t342 - 2 * math.pi
    t462 = math.acos((L26 ** 2 + L46 ** 2 - L24 ** 2) / (2 * L26 * L46))
    t26H = t46H + t462
    z6 = np.cross(z_e, x6)
    R6 = np.column_stack([x6, np.cross(z6, x6), z6])
    u = R6.T @ -v
    phi = math.atan2(u[1], u[0])
    big = math.asin(-L26 * math.cos(t26H) / math.hypot(u[0], u[1]))
    tP26 = 1.5 * math.pi - t462 - t246 - t342
    LP6 = L26 * math.sin(tP26) / math.sin(math.pi - tP26 - t26H)
    out = []
    for q6 in (math.pi - big - phi, big - phi):
        q6 += 2 * math.pi * (int(q6 < r.lower[5]) - int(q6 > r.upper[5]))
        z5 = R6 @ np.array([math.sin(q6), math.cos(q6), 0.0])
        P = W - LP6 * z5
        z3 = (P - S) / np.linalg.norm(P - S)
        if abs(z3[2]) > 0.999:
            return None
        y3 = np.cross(P - S, v)
        x3 = np.cross(y3 / np.linalg.norm(y3), z3)
        q1 = math.atan2(z3[1], z3[0])
        for q1, q2 in ((q1, math.acos(z3[2])), (q1 - math.copysign(math.pi, q1),
                                                -math.acos(z3[2]))):
            R_0_2 = _rot_x_z(0.0, q1) @ _rot_x_z(j[1].alpha, q2)
            x = R_0_2.T @ x3
            q3 = math.atan2(x[2], x[0])
            R_0_5 = R6 @ _rot_x_z(j[5].alpha, q6).T
            w = R_0_5.T @ (S + d3 * z3 + a3 * x3 - W + d5 * z5)
            q = np.array([q1, q2, q3, q4, -math.atan2(w[1], w[0]), q6, q7])
            if np.all((q > r.lower) & (q < r.upper)):
                out.append(q)
    return out


def test_the_panda_with_joint_7_held_has_he_and_liu_s_solutions():
    """Every solution of He & Liu's closed form (written out in the test from their paper) is
    one of ours, and ours within the limits on their elbow branch (their q_4) are exactly
    theirs: 1,000 random in-limit configurations, each solution checked by FK."""
    r = load_robot('panda')
    rng = np.random.default_rng(21)
    checked = 0
    for _ in range(1000):
        q = rng.uniform(r.lower, r.upper)
        T = kin.end_pose(r, q)
        theirs = _he_liu_panda(r, T, q[6])
        if theirs is None:
            continue
        res = solve_ik(r, T, free_value=q[6])
        ours = [s for s, ok in zip(res.solutions, res.within_limits) if ok]
        for s in theirs:
            assert _pose_error(r, s, T) < 1e-9
        same_elbow = [s for s in ours if theirs and abs(s[3] - theirs[0][3]) < 1e-9]
        assert len(same_elbow) == len(theirs)
        for s in theirs:
            assert min(_wrapped(r, s, t) for t in same_elbow) < 1e-9
        checked += len(theirs)
    assert checked > 1000


@pytest.mark.parametrize('name', ['panda', 'iiwa14'])
def test_a_free_joint_arms_seeded_answer_is_the_search_s_first_value(name):
    """The usual seeded request is answered in one call with the free joint at the seed's
    value (clipped into its limits): every solution of ``free_value`` there, and the search's
    answer; a NaN seed still gets the seed's error."""
    from dh_kinematics.ik.route import free_joint_structure
    from dh_kinematics.ik.solve import solve_closed_form
    r = load_robot(name)
    k = free_joint_structure(r)[0]
    rng = np.random.default_rng(4)
    for _ in range(100):
        q = rng.uniform(r.lower, r.upper)
        T = kin.end_pose(r, q)
        seed = q + rng.normal(0, 0.1, r.n)
        res = solve_ik(r, T, seed=seed)
        held = solve_closed_form(r, T, seed, free_value=min(max(seed[k], r.lower[k]),
                                                            r.upper[k]))
        assert res.success and _pose_error(r, res.q, T) < 1e-9
        if held is not None and held.success:
            np.testing.assert_array_equal(res.solution_array, held.solution_array)
    seed = np.full(r.n, np.nan)
    with pytest.raises(ValueError, match='seed'):
        solve_ik(r, T, seed=seed)


@pytest.mark.parametrize('rows,family', [
    # axes 1, 2, 3 meet (a spherical shoulder), axes 4 || 5: wrist_2_3_parallel read from the end
    ([(0, -HP, 0.4, 0), (0, HP, 0, 0), (0, -HP, 0.3, 0), (0.5, 0, 0, 0), (0.4, HP, 0, 0),
      (0, 0, 0.1, 0)], 'base_wrist_4_5_parallel'),
    # axes 1, 2, 3 meet, axes 5 and 6 meet
    ([(0, -HP, 0.4, 0), (0, HP, 0, 0), (0, -HP, 0.3, 0), (0.3, HP, 0.2, 0), (0, -HP, 0.1, 0),
      (0, 0, 0.1, 0)], 'base_wrist_5_6_intersecting'),
])
def test_arms_whose_first_three_axes_meet(rows, family):
    """Hand-made tables (no vendor's): the families solved on the chain read from the end."""
    r = _robot('base_wrist', rows, [(-math.pi, math.pi)] * 6)
    assert structure(r) == family
    rng = np.random.default_rng(12)
    for _ in range(2000):
        q = rng.uniform(-math.pi, math.pi, 6)
        T = kin.end_pose(r, q)
        res = solve_ik(r, T, seed=rng.uniform(-math.pi, math.pi, 6))
        assert res.success and res.solver == 'analytic:' + family
        _assert_solutions(r, res.solutions, T, q)


@pytest.mark.parametrize('table_seed', [5, 6, 7])
def test_pieper_general_case_against_eaik(table_seed):
    """Spherical wrist on a positioning arm with no parallel or meeting axes (random link
    lengths and twists, seeded): Pieper's quartic (wrist_general). 2,000 configurations: the
    generating joints among the solutions, all FK-checked, every in-limit EAIK solution
    (EAIK's 6R-SPHERICAL_NO_PARALLEL_NO_INTERSECTING) among ours.
    """
    pytest.importorskip('eaik.IK_DH')
    g = np.random.default_rng(table_seed)
    rows = [(g.uniform(0.05, 0.4), g.uniform(-math.pi, math.pi), g.uniform(0.05, 0.4), 0)
            for _ in range(3)] + [(0, HP, 0.4, 0), (0, -HP, 0, 0), (0, 0, 0.1, 0)]
    r = _robot('pieper', rows, [(-math.pi, math.pi)] * 6)
    assert structure(r) == 'wrist_general', explain(r)
    bot = _eaik(r)
    rng = np.random.default_rng(table_seed + 100)
    checked = 0
    for _ in range(2000):
        q = rng.uniform(-math.pi, math.pi, 6)
        T = kin.end_pose(r, q)
        res = solve_ik(r, T, seed=rng.uniform(-math.pi, math.pi, 6))
        assert res.success and res.solver == 'analytic:wrist_general'
        _assert_solutions(r, res.solutions, T, q)
        # EAIK marks this family's answers least-squares and returns wrong ones beside the
        # right: its answers that pass FK must be ours
        for qe in np.atleast_2d(bot.IK(T).Q):
            if _pose_error(r, qe, T) > 1e-7:
                continue
            # near a positioning singularity 1e-7 of pose is more than 1e-6 of joint angle
            assert min(_wrapped(r, s, qe) for s in res.solutions) < 1e-4
            checked += 1
    assert checked > 2000
