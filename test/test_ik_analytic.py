"""Closed-form IK: picked from the DH structure; the solutions include the generating joints."""

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import IKStatus, solve_analytic, solve_ik, structure
from dh_kinematics.robot import Joint, Robot
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms import rotation_vector_from_matrix


def _angle_diff(a, b, prismatic=None):
    d = np.abs((np.asarray(a) - b + np.pi) % (2 * np.pi) - np.pi)
    if prismatic is not None:
        d[..., prismatic] = np.abs(np.asarray(a) - b)[..., prismatic]
    return d.max()


def test_structure_comes_from_the_table_not_the_name():
    assert structure(load_robot('ur5e')) == 'three_parallel'
    assert structure(load_robot('ur10e')) == 'three_parallel'
    assert structure(load_robot('spong_planar_elbow')) == 'planar_2r'
    assert structure(load_robot('puma560')) == 'wrist_2_3_parallel'
    assert structure(load_robot('stanford_arm')) == 'wrist_1_2_intersecting'
    assert structure(load_robot('scara')) == 'scara'
    assert structure(load_robot('spong_cylindrical')) == 'cylindrical'
    for name in ('panda', 'iiwa14'):
        assert structure(load_robot(name)) is None
    # a UR-shaped table under another name is recognised; a twist of the other sign is the
    # same arm (the same axes); one that tilts axis 3 out of parallel leaves no closed form
    ur = load_robot('ur5e')
    renamed = Robot('my_arm', 'standard', ur.joints, T_n_tool=ur.T_n_tool, tool_frame='t')
    assert structure(renamed) == 'three_parallel'
    j = ur.joints
    twisted = Robot('x', 'standard', (j[0], j[1], j[2], Joint(
        j[3].name, 'revolute', 0.0, -np.pi / 2, j[3].d, 0.0, -6, 6, j[3].frame)) + j[4:])
    assert structure(twisted) == 'three_parallel'
    tilted = Robot('x', 'standard', (j[0], Joint(
        j[1].name, 'revolute', j[1].a, 0.3, 0.0, 0.0, -6, 6, j[1].frame)) + j[2:])
    assert structure(tilted) is None


@pytest.mark.parametrize('name,kind', [('ur5e', 'three_parallel'), ('ur10e', 'three_parallel'),
                                       ('puma560', 'wrist_2_3_parallel'),
                                       ('stanford_arm', 'wrist_1_2_intersecting')])
def test_closed_form_contains_the_generating_joints(name, kind):
    r = load_robot(name)
    rng = np.random.default_rng(11)
    lo = np.where(r.is_prismatic, r.lower, -np.pi)
    hi = np.where(r.is_prismatic, r.upper, np.pi)
    counts = []
    for q in rng.uniform(lo, hi, size=(2000, 6)):
        T = kin.end_pose(r, q)
        got, sols = solve_analytic(r, T)
        assert got == kind
        assert min(_angle_diff(s, q, r.is_prismatic) for s in sols) < 1e-7
        err = np.abs(kin.end_pose(r, np.array(sols)) - T).max()
        assert err < 1e-9
        counts.append(len(sols))
    assert max(counts) == 8 and np.mean(counts) > 6


def test_stanford_arm_closed_form_by_hand():
    # Spong sec. 3.3.2 with this table (a_i = 0, alpha_1 = -90, alpha_2 = 90): the wrist
    # centre is o_c = (-d2 s1 + d3 s2 c1, d2 c1 + d3 s2 s1, d1 + d3 c2), derived by hand
    r = load_robot('stanford_arm')
    d1, d2, d6 = r.joints[0].d, r.joints[1].d, r.joints[5].d
    t1, t2, d3 = 0.4, 0.7, 0.8
    q = np.array([t1, t2, d3, 0.3, -0.5, 0.2])
    T = kin.end_pose(r, q)
    oc = T[:3, 3] - d6 * T[:3, 2]
    s1, c1, s2, c2 = np.sin(t1), np.cos(t1), np.sin(t2), np.cos(t2)
    np.testing.assert_allclose(oc, [-d2 * s1 + d3 * s2 * c1, d2 * c1 + d3 * s2 * s1,
                                    d1 + d3 * c2], atol=1e-15)
    res = solve_ik(r, T, seed=q + 0.01)
    assert res.success and res.solver == 'analytic:wrist_1_2_intersecting'
    assert np.abs(res.q - q).max() < 1e-9
    # 8 solutions: d3 = +-|o_c - o_2| with two theta_1 each, times two wrist branches;
    # only those with d3 within the stroke are within the limits
    assert len(res.solutions) == 8
    for s, inside in zip(res.solutions, res.within_limits):
        assert abs(abs(s[2]) - d3) < 1e-9
        assert inside == bool(r.within_limits(s))


def test_spherical_wrist_singularity_keeps_the_seed_wrist_angle():
    r = load_robot('puma560')
    q = np.array([0.3, -0.4, 0.5, 0.7, 0.0, -0.2])      # theta_5 = 0: axes 4 and 6 aligned
    T = kin.end_pose(r, q)
    res = solve_ik(r, T, seed=q)
    assert res.success and res.solver == 'analytic:wrist_2_3_parallel'
    assert np.abs(res.q - q).max() < 1e-7              # theta_4 taken from the seed
    assert np.abs(kin.end_pose(r, np.array(res.solutions)) - T).max() < 1e-9


def test_planar_elbow_up_and_down_example_3_1():
    r = load_robot('spong_planar_elbow')
    q = np.array([0.4, 1.1])
    kind, sols = solve_analytic(r, kin.end_pose(r, q))
    assert kind == 'planar_2r' and len(sols) == 2
    assert min(_angle_diff(s, q) for s in sols) < 1e-12
    # the other branch mirrors the elbow: theta2 -> -theta2
    other = [s for s in sols if _angle_diff(s, q) > 1e-6][0]
    assert other[1] == pytest.approx(-q[1], abs=1e-12)
    # fully stretched: a single (double) solution
    kind, sols = solve_analytic(r, kin.end_pose(r, [0.3, 0.0]))
    assert all(_angle_diff(s, [0.3, 0.0]) < 1e-7 for s in sols)
    # out of reach: none
    T = np.eye(4)
    T[0, 3] = 5.0
    assert solve_analytic(r, T) == ('planar_2r', [])


def test_solve_ik_uses_the_closed_form_and_orders_by_seed():
    r = load_robot('ur5e')
    q = np.array([0.5, -1.3, 1.6, -0.9, 1.2, -0.4])
    T = kin.end_pose(r, q)
    res = solve_ik(r, T, seed=q + 0.01)
    assert res.success and res.solver == 'analytic:three_parallel'
    assert np.abs(res.q - q).max() < 1e-7        # closest to the seed first
    assert len(res.solutions) == 8 and all(res.within_limits)
    d = [np.linalg.norm(s - q) for s in res.solutions]
    assert d == sorted(d)


def test_joint_limits_status_when_no_solution_is_inside():
    ur = load_robot('ur5e')
    tight = tuple(Joint(j.name, j.type, j.a, j.alpha, j.d, j.theta, -0.01, 0.01, j.frame)
                  for j in ur.joints)
    r = Robot('tight', 'standard', tight, T_n_tool=ur.T_n_tool, tool_frame='tool0')
    T = kin.end_pose(ur, [0.5, -1.3, 1.6, -0.9, 1.2, -0.4])
    res = solve_ik(r, T, timeout=0.01)
    assert res.status is IKStatus.JOINT_LIMITS and not res.success
    assert res.solutions and not any(res.within_limits)


@pytest.mark.parametrize('name,q,solver', [
    ('ur5e', [0.3, -1.0, 1.2, -0.5, 0.0, 0.1], 'analytic'),    # wrist singular: q5 = 0
    ('ur5e', [0.3, -1.0, 0.0, -0.5, 0.8, 0.1], 'analytic'),    # elbow fully stretched: q3 = 0
    # upright, stretched and wrist singular at once: the solutions form a 1-D family in which
    # q6 sets o_4 (o_4 = o_5 - d_5 z_4 turns with q6), so the seed's q6 leaves the stretched
    # arm out of reach; the numerical solver answers
    ('ur5e', [0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0], 'numeric'),
    ('puma560', [0.3, -0.4, 0.5, 0.7, 0.0, -0.2], 'analytic'),  # wrist singular: q5 = 0
    ('puma560', [0.2, 0.3, -np.arctan2(0.0203, 0.4318), 0.1, 0.5, 0.2], 'analytic'),  # stretched
    ('stanford_arm', [0.4, 0.0, 0.8, 0.3, 0.5, 0.2], 'analytic'),  # q2 = 0: o_c on the z_0 axis
    ('stanford_arm', [0.4, 0.7, 0.8, 0.3, 0.0, 0.2], 'analytic'),  # wrist singular: q5 = 0
])
def test_closed_forms_at_singular_configurations(name, q, solver):
    r = load_robot(name)
    q = np.array(q)
    T = kin.end_pose(r, q)
    res = solve_ik(r, T, seed=q + 0.01)
    assert res.success and res.solver.startswith(solver + ':'), res.message
    # every returned solution reaches the target (FK here, errors computed independently):
    # to rounding for a closed form, within the 1e-6 tolerances for the numerical solver
    tol = 1e-9 if solver == 'analytic' else 1e-6
    for s in res.solutions:
        P = kin.end_pose(r, s)
        assert np.linalg.norm(P[:3, 3] - T[:3, 3]) < tol
        assert np.linalg.norm(rotation_vector_from_matrix(P[:3, :3].T @ T[:3, :3])) < tol
    assert r.within_limits(res.q)


def test_family_registry_is_consistent_and_an_unknown_code_raises():
    from dh_kinematics.kernels import ik as ak
    from dh_kinematics.ik.families import family, FAMILIES
    assert len({f.name for f in FAMILIES}) == len({f.code for f in FAMILIES}) == len(FAMILIES)
    assert sorted(f.code for f in FAMILIES) == sorted(row[1] for row in ak.FAMILIES)
    # each family's joints, as its recognizer counts them
    joints = {row[0]: row[2] for row in ak.FAMILIES}
    assert all(joints[f.name] == f.conditions.n for f in FAMILIES)
    with pytest.raises(ValueError, match="unknown analytic IK family 'nope'"):
        family('nope')
    r = load_robot('ur5e')
    with pytest.raises(ValueError, match='unknown analytic family code'):
        ak.candidates(99, r.kernel_pack, np.eye(4), np.zeros(6))


def test_the_family_table_s_conditions_read_as_written():
    """A row's conditions text (native/ik/families.hpp) on hand-placed axes: the triples, the
    gate of an ``off`` condition, a prismatic joint's, the pattern and a malformed text."""
    from dh_kinematics.ik.families import Axes, conditions_of, Pattern
    test, pattern = conditions_of('parallel 1 2; meet 2 3; off 1 at 2 3: corner')
    assert pattern == Pattern(((0, 1),), ((1, 2),))
    # axes 1 and 2 along z through x = 0 and x = 1, axis 3 along x through (1, 0, 0.5): it
    # meets axis 2 there, 1 m from axis 1
    h = np.array([[0, 0, 1], [0, 0, 1], [1, 0, 0]], float)
    r = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0.5]], float)
    got = test(Axes(h, r, 'RRR'))
    assert [(t, ok) for t, ok, _ in got] == [
        ('axes 1, 2 parallel', True), ('axes 2 and 3 meet', True),
        ('axis 1 off the corner', True)]
    assert got[2][2] == '1 m from it'
    r_on = r.copy()
    r_on[0] = [1, 0, -2]                      # axis 1 on axis 2's line: through the corner
    assert test(Axes(h, r_on, 'RRR'))[2][1] is False
    assert len(test(Axes(h, r_on, 'PRR'))) == 2      # a prismatic joint 1 moves the point
    tilted = h.copy()
    tilted[0] = [0, 0.6, 0.8]                 # not parallel: the off condition is not reached
    assert [ok for _, ok, _ in test(Axes(tilted, r, 'RRR'))] == [False, True]
    with pytest.raises(ValueError, match="unknown condition 'parralel 1 2'"):
        conditions_of('parralel 1 2')


@pytest.mark.parametrize('signs', [(1, 1, 1), (-1, -1, 1), (-1, 1, -1), (1, -1, -1)])
def test_industrial_arms_with_a_shoulder_offset(signs):
    """KUKA / ABB / Fanuc-type tables (a_1, a_3, d_4 != 0, spherical wrist), sign variants.

    Dimensions of a 16 kg-class industrial arm (a_1 = 0.26, a_2 = 0.68, a_3 = 0.035,
    d_1 = 0.675, d_4 = 0.67, d_6 = 0.158 m, KUKA KR 16-like; not a vendor table), the alpha
    signs of the conventions in use. The generating joints are in the solution set, every
    solution passes FK.
    """
    s1, s3, s4 = signs
    hp = np.pi / 2
    rows = [(0.26, s1 * hp, 0.675), (0.68, 0.0, 0.0), (0.035, s3 * hp, 0.0),
            (0.0, s4 * hp, 0.67), (0.0, -s4 * hp, 0.0), (0.0, 0.0, 0.158)]
    r = Robot('industrial', 'standard', tuple(
        Joint(f'j{i}', 'revolute', a, al, d, 0.0, -np.pi, np.pi, f'l{i}')
        for i, (a, al, d) in enumerate(rows, start=1)))
    assert structure(r) == 'wrist_2_3_parallel'
    rng = np.random.default_rng(3)
    counts = []
    for q in rng.uniform(-np.pi, np.pi, size=(2000, 6)):
        T = kin.end_pose(r, q)
        got, sols = solve_analytic(r, T)
        assert got == 'wrist_2_3_parallel'
        assert min(_angle_diff(s, q, r.is_prismatic) for s in sols) < 1e-7
        assert np.abs(kin.end_pose(r, np.array(sols)) - T).max() < 1e-9
        counts.append(len(sols))
    assert max(counts) == 8
    res = solve_ik(r, kin.end_pose(r, np.full(6, 0.4)), seed=np.zeros(6))
    assert res.success and res.solver == 'analytic:wrist_2_3_parallel' and len(res.solutions) >= 4


def test_explain_names_the_first_requirement_each_family_misses():
    from dh_kinematics.ik.route import explain
    why = dict(explain(load_robot('ur5e')))
    assert why['three_parallel'] is None
    assert why['planar_2r'] == 'needs 2 joints (has 6)'
    assert why['wrist_2_3_parallel'] == 'needs axes 4, 5, 6 meet at one point (spherical ' \
        'wrist) (has axis 6 passes 0.0997 m from the meeting point of 4 and 5)'   # UR's d_5
    # a UR with its wrist offset broken by 5 cm: which requirement, and by how much
    r = load_robot('ur5e')
    joints = list(r.joints)
    joints[4] = Joint(**{**joints[4].__dict__, 'a': 0.05})
    bent = Robot('bent', 'standard', tuple(joints))
    assert structure(bent) is None
    assert dict(explain(bent))['three_parallel'] == 'needs axes 5 and 6 meet (has 0.05 m apart)'
    assert dict(explain(load_robot('panda')))['three_parallel'] == 'needs 6 joints (has 7)'
    assert dict(explain(load_robot('panda')))['wrist_2_3_parallel'] == 'needs 6 joints (has 7)'


def test_a_solution_on_a_joint_limit_is_within_the_limits():
    """Targets whose configuration has a joint exactly on a limit (200 per arm, each joint in
    turn at its lower or upper end; the Stanford arm's stroke d_3 included): the closed form's
    solution is within the limits whatever its kernel's last bit (within AT_LIMIT past it,
    put on the limit) and reaches the target. Without AT_LIMIT 16 of the Stanford arm's 200
    came out a few ulp past the limit (JOINT_LIMITS_VIOLATED).
    """
    from dh_kinematics.geometry import TOLERANCES
    assert TOLERANCES['AT_LIMIT'] == 1e-13
    rng = np.random.default_rng(0)
    for name in ('stanford_arm', 'puma560', 'kuka_kr5'):
        r = load_robot(name)
        for t in range(200):
            q = rng.uniform(r.lower, r.upper)
            i = t % r.n
            q[i] = (r.lower if t % 2 else r.upper)[i]
            T = kin.end_pose(r, q)
            res = solve_ik(r, T, seed=q + 0.01)
            assert res.success, (name, q, res.message)
            assert np.all((r.lower <= res.q) & (res.q <= r.upper))
            assert np.abs(kin.end_pose(r, res.q) - T).max() < 1e-12


def test_a_planar_3r_arm_both_elbows_and_the_orientation_in_the_plane():
    """Spong Example 3.1 with a third link: the wrist point o_2 = o_3 - a_3 (c_phi, s_phi)
    (phi = theta_1 + theta_2 + theta_3, from the end frame's x axis) takes the two-link
    solution, theta_3 = phi - theta_1 - theta_2; both elbows, in the table as written and in
    Craig's convention, every answer FK-checked; the batch gives the single call's answers.
    """
    from dh_kinematics.ik import solve_ik_batch
    from dh_kinematics.urdf import robot_to_urdf
    from dh_kinematics.urdf_import import robot_from_urdf
    js = tuple(Joint(f'j{i + 1}', 'revolute', a, 0.0, 0.0, 0.0, -np.pi, np.pi, f'link{i + 1}')
               for i, a in enumerate((0.5, 0.4, 0.2)))
    r = Robot('planar3', 'standard', js)
    craig = robot_from_urdf(robot_to_urdf(r), convention='modified')
    rng = np.random.default_rng(31)
    for arm in (r, craig):
        assert structure(arm) == 'planar_3r'
        Q = rng.uniform(-2.5, 2.5, (200, 3))
        T = kin.end_pose(arm, Q)
        for q, t in zip(Q, T):
            # the hand computation: the wrist point and phi from the table
            phi = q.sum()
            wrist = t[:2, 3] - 0.2 * np.array([np.cos(phi), np.sin(phi)])
            c2 = (wrist @ wrist - 0.5 ** 2 - 0.4 ** 2) / (2 * 0.5 * 0.4)
            res = solve_ik(arm, t, seed=q + 0.01)
            assert res.success and res.solver == 'analytic:planar_3r'
            assert len(res.solutions) == (1 if abs(abs(c2) - 1) < 1e-12 else 2)
            assert np.abs(res.q - q).max() < 1e-9
            for s in res.solutions:
                assert np.abs(kin.end_pose(arm, s) - t).max() < 1e-12
                assert np.cos(s[1]) == pytest.approx(c2, abs=1e-12)
        b = solve_ik_batch(arm, T, seeds=Q + 0.01)
        assert b.success.all() and np.abs(b.q - Q).max() < 1e-9
