"""Forward kinematics and Jacobian (ch. 3) against closed forms and independent computations."""

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.robot import Joint, Robot
from dh_kinematics.robot_yaml import load_robot, shipped_robots
from dh_kinematics.transforms import rotation_vector_from_matrix
from helpers import random_q, rot

ROBOTS = shipped_robots()


def _h(R=np.eye(3), p=(0, 0, 0)):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def independent_fk(robot, q):
    """FK written from the book's products of basic transforms, sharing no code with the core.

    Standard (eq. 3.10): Rot_{z,theta} Trans_{z,d} Trans_{x,a} Rot_{x,alpha};
    modified (Craig): Rot_{x,alpha} Trans_{x,a} Rot_{z,theta} Trans_{z,d}.
    """
    T = np.eye(4)
    out = [T]
    for j, qi in zip(robot.joints, q):
        theta = j.theta + (0 if j.is_prismatic else qi)
        d = j.d + (qi if j.is_prismatic else 0)
        rz, tz = _h(rot('z', theta)), _h(p=(0, 0, d))
        tx, rx = _h(p=(j.a, 0, 0)), _h(rot('x', j.alpha))
        A = rx @ tx @ rz @ tz if robot.modified else rz @ tz @ tx @ rx
        T = T @ A
        out.append(T)
    if robot.T_n_tool is not None:
        out.append(T @ robot.T_n_tool)
    return np.array(out)


def planar(a1, a2):
    return Robot('planar', 'standard', (
        Joint('j1', 'revolute', a1, 0.0, 0.0, 0.0, -np.pi, np.pi, 'l1'),
        Joint('j2', 'revolute', a2, 0.0, 0.0, 0.0, -np.pi, np.pi, 'l2')))


def test_example_3_1_planar_elbow_closed_form():
    rng = np.random.default_rng(31)
    for _ in range(200):
        a1, a2 = rng.uniform(0.1, 2.0, 2)
        t1, t2 = rng.uniform(-np.pi, np.pi, 2)
        T = kin.forward_kinematics(planar(a1, a2), [t1, t2])
        c1, s1, c12, s12 = np.cos(t1), np.sin(t1), np.cos(t1 + t2), np.sin(t1 + t2)
        np.testing.assert_allclose(T[1], [[c1, -s1, 0, a1 * c1], [s1, c1, 0, a1 * s1],
                                          [0, 0, 1, 0], [0, 0, 0, 1]], atol=1e-15)  # A_1
        np.testing.assert_allclose(T[2], [[c12, -s12, 0, a1 * c1 + a2 * c12],
                                          [s12, c12, 0, a1 * s1 + a2 * s12],
                                          [0, 0, 1, 0], [0, 0, 0, 1]], atol=1e-15)  # T_2^0


def test_example_3_2_cylindrical_closed_form():
    rng = np.random.default_rng(32)
    for _ in range(200):
        d1 = rng.uniform(0.1, 1.0)
        r = Robot('cyl', 'standard', (
            Joint('j1', 'revolute', 0.0, 0.0, d1, 0.0, -np.pi, np.pi, 'l1'),
            Joint('j2', 'prismatic', 0.0, -np.pi / 2, 0.0, 0.0, 0, 1, 'l2'),
            Joint('j3', 'prismatic', 0.0, 0.0, 0.0, 0.0, 0, 1, 'l3')))
        t1, d2, d3 = rng.uniform(-np.pi, np.pi), rng.uniform(0, 1), rng.uniform(0, 1)
        c1, s1 = np.cos(t1), np.sin(t1)
        T = kin.forward_kinematics(r, [t1, d2, d3])[-1]
        np.testing.assert_allclose(T, [[c1, 0, -s1, -s1 * d3], [s1, 0, c1, c1 * d3],
                                       [0, -1, 0, d1 + d2], [0, 0, 0, 1]], atol=1e-15)


def test_example_3_3_scara_closed_form():
    r = load_robot('scara')
    a1, a2, d4 = r.joints[0].a, r.joints[1].a, r.joints[3].d
    rng = np.random.default_rng(33)
    for q in random_q(r, rng, 200):
        t1, t2, d3, t4 = q
        c1, s1 = np.cos(t1), np.sin(t1)
        c12, s12 = np.cos(t1 + t2), np.sin(t1 + t2)
        c4, s4 = np.cos(t4), np.sin(t4)
        T = kin.forward_kinematics(r, q)[-1]
        np.testing.assert_allclose(T, [
            [c12 * c4 + s12 * s4, -c12 * s4 + s12 * c4, 0, a1 * c1 + a2 * c12],
            [s12 * c4 - c12 * s4, -s12 * s4 - c12 * c4, 0, a1 * s1 + a2 * s12],
            [0, 0, -1, -d3 - d4], [0, 0, 0, 1]], atol=1e-15)


@pytest.mark.parametrize('name', ROBOTS)
def test_fk_of_every_frame_matches_the_independent_product(name):
    r = load_robot(name)
    Q = random_q(r, np.random.default_rng(hash(name) % 2**32), 1000)
    T = kin.forward_kinematics(r, Q)
    assert T.shape == (1000, len(r.frame_names), 4, 4)
    ref = np.array([independent_fk(r, q) for q in Q])
    assert np.abs(T - ref).max() < 1e-12
    # batch equals single calls, bit for bit
    for i in range(0, 1000, 97):
        np.testing.assert_array_equal(kin.forward_kinematics(r, Q[i]), T[i])


def _standard_as_modified(r):
    """The same chain in Craig's convention: (a_i, alpha_i) move to joint i + 1 (sec. 3.2).

    Tx(a) Rx(alpha) = Rx(alpha) Tx(a), so Spong's product regroups into Craig's A matrices and a
    last fixed transform Tx(a_n) Rx(alpha_n) T_tool.
    """
    js = []
    prev_a, prev_alpha = 0.0, 0.0
    for j in r.joints:
        js.append(Joint(j.name, j.type, prev_a, prev_alpha, j.d, j.theta, j.lower, j.upper,
                        j.frame + '_craig'))
        prev_a, prev_alpha = j.a, j.alpha
    last = _h(p=(prev_a, 0, 0)) @ _h(rot('x', prev_alpha))
    tool = last @ (r.T_n_tool if r.T_n_tool is not None else np.eye(4))
    return Robot(r.name + '_mod', 'modified', tuple(js), T_n_tool=tool, tool_frame='tool_m')


@pytest.mark.parametrize('name', [n for n in ROBOTS if load_robot(n).convention == 'standard'])
def test_standard_and_modified_dh_give_the_same_tool_pose(name):
    r = load_robot(name)
    m = _standard_as_modified(r)
    Q = random_q(r, np.random.default_rng(3), 1000)
    assert np.abs(kin.end_pose(r, Q) - kin.end_pose(m, Q)).max() < 1e-12


def test_relative_transforms_eq_3_3():
    r = load_robot('puma560')
    q = random_q(r, np.random.default_rng(4), 1)[0]
    A = kin.link_transforms(r, q)
    T24 = kin.relative_transform(r, q, 2, 4)
    np.testing.assert_allclose(T24, A[2] @ A[3], atol=1e-14)        # A_3 A_4
    np.testing.assert_allclose(kin.relative_transform(r, q, 3, 3), np.eye(4), atol=0)
    np.testing.assert_allclose(kin.relative_transform(r, q, 4, 2), np.linalg.inv(T24), atol=1e-14)
    np.testing.assert_allclose(kin.relative_transform(r, q, 'base_link', 'link6'),
                               kin.forward_kinematics(r, q)[6], atol=1e-15)
    with pytest.raises(ValueError, match='out of range'):
        kin.relative_transform(r, q, 0, 9)


def _fd_jacobian(r, q, h=1e-6):
    J = np.zeros((6, r.n))
    for i in range(r.n):
        dq = np.zeros(r.n)
        dq[i] = h
        Tp, Tm = kin.end_pose(r, q + dq), kin.end_pose(r, q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        J[3:, i] = rotation_vector_from_matrix(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
    return J


@pytest.mark.parametrize('name', ROBOTS)
def test_jacobian_matches_central_differences(name):
    r = load_robot(name)
    Q = random_q(r, np.random.default_rng(5), 50)
    J = kin.jacobian(r, Q)
    assert J.shape == (50, 6, r.n)
    for q, Jq in zip(Q, J):
        np.testing.assert_allclose(Jq, _fd_jacobian(r, q), atol=2e-8)
    # tool-frame Jacobian is the base one rotated into the end frame
    Jt = kin.jacobian(r, Q, frame='tool')
    R = kin.end_pose(r, Q)[:, :3, :3]
    Rt = np.swapaxes(R, 1, 2)
    np.testing.assert_allclose(Jt[:, :3], Rt @ J[:, :3], atol=1e-14)
    np.testing.assert_allclose(Jt[:, 3:], Rt @ J[:, 3:], atol=1e-14)
    np.testing.assert_array_equal(kin.jacobian(r, Q[7]), J[7])


def test_singularities_and_manipulability():
    ur = load_robot('ur5e')
    q = np.array([0.3, -1.0, 1.2, -0.5, 0.8, 0.1])
    assert not kin.is_singular(ur, q)
    assert kin.manipulability(ur, q) > 1e-3
    # wrist singularity: q5 = 0 aligns the axes of joints 4 and 6
    q_wrist = q.copy()
    q_wrist[4] = 0.0
    assert kin.is_singular(ur, q_wrist)
    assert kin.manipulability(ur, q_wrist) < 1e-12
    # elbow fully stretched: q3 = 0
    q_elbow = q.copy()
    q_elbow[2] = 0.0
    assert kin.is_singular(ur, q_elbow)
    # planar 2R: the Jacobian in closed form; singular exactly when theta2 = 0 or pi
    r = planar(1.0, 0.8)
    t1, t2 = 0.4, 0.7
    s1, c1, s12, c12 = np.sin(t1), np.cos(t1), np.sin(t1 + t2), np.cos(t1 + t2)
    J = np.array([[-s1 - 0.8 * s12, -0.8 * s12], [c1 + 0.8 * c12, 0.8 * c12],
                  [0, 0], [0, 0], [0, 0], [1, 1]])
    np.testing.assert_allclose(kin.jacobian(r, [t1, t2]), J, atol=1e-15)
    assert kin.manipulability(r, [t1, t2]) == pytest.approx(np.sqrt(np.linalg.det(J.T @ J)),
                                                            rel=1e-12)
    xy = (0, 1)
    assert kin.manipulability(r, [t1, t2], rows=xy) == pytest.approx(0.8 * np.sin(t2), rel=1e-12)
    assert kin.is_singular(r, [0.4, 0.0], rows=xy) and kin.is_singular(r, [0.4, np.pi], rows=xy)
    assert not kin.is_singular(r, [0.4, 0.3], rows=xy)
    # batch shape
    assert kin.is_singular(ur, np.stack([q, q_wrist])).tolist() == [False, True]


def test_joint_limits():
    r = load_robot('panda')
    q = (r.lower + r.upper) / 2
    assert r.within_limits(q)
    assert r.limit_violations(q) == []
    q2 = q.copy()
    q2[3] = 0.0
    assert not r.within_limits(q2)
    assert r.limit_violations(q2) == ['panda_joint4: 0 > upper limit -0.0698']
    assert r.within_limits(np.stack([q, q2])).tolist() == [True, False]
    np.testing.assert_array_equal(r.clip_to_limits(q2)[3], r.upper[3])


@pytest.mark.parametrize('q,match', [
    (np.zeros(5), r'q: expected 6 joint values for ur5e \(shoulder_pan_joint, .*got shape \(5,\)'),
    (np.zeros((3, 7)), r'got shape \(3, 7\)'),
    (0.0, r'got shape \(\)'),
    ([0, 0, np.nan, 0, 0, 0], r"q: joint 'elbow_joint' is nan \(not finite\)"),
    ([[0] * 6, [0, 0, 0, 0, 0, np.inf]], r"joint 'wrist_3_joint' is inf"),
])
def test_bad_joint_vectors(q, match):
    r = load_robot('ur5e')
    for f in (kin.forward_kinematics, kin.jacobian, kin.link_transforms):
        with pytest.raises(ValueError, match=match):
            f(r, q)


def test_world_transform_and_batch_shapes():
    r = load_robot('scara')
    Q = random_q(r, np.random.default_rng(6), 12).reshape(3, 4, 4)
    T = kin.forward_kinematics(r, Q)
    assert T.shape == (3, 4, 5, 4, 4)
    Tw = kin.forward_kinematics(r, Q, world=True)
    np.testing.assert_allclose(Tw, r.T_world_base @ T, atol=1e-15)
    big = random_q(r, np.random.default_rng(7), 500)  # parallel path
    np.testing.assert_array_equal(kin.forward_kinematics(r, big)[123],
                                  kin.forward_kinematics(r, big[123]))


@pytest.mark.parametrize('name', ROBOTS)
def test_kernel_pack_layout_helpers_agree_with_the_model(name):
    from dh_kinematics.kernels import chain as _kernels
    r = load_robot(name)
    has_tool = r.T_n_tool is not None
    assert _kernels.has_tool_at(r.kernel_pack, r.n) == has_tool
    assert _kernels.n_frames(r.n, has_tool) == r.n_frames == len(kin.forward_kinematics(
        r, r.q_home))
    assert [_kernels.is_prismatic_at(r.kernel_pack, i) for i in range(r.n)] == \
        [j.is_prismatic for j in r.joints]


@pytest.mark.parametrize('name', [n for n in ROBOTS if load_robot(n).convention == 'standard'])
def test_fixed_link_factors_split_eq_3_10(name):
    """A_i = Rot_{z,theta} Trans_{z,d} F_i with F_i = Trans_{x,a} Rot_{x,alpha}, by hand."""
    r = load_robot(name)
    q = np.random.default_rng(2).uniform(np.maximum(r.lower, -3), np.minimum(r.upper, 3))
    A, F = kin.link_transforms(r, q), kin.fixed_link_factors(r)
    for i, j in enumerate(r.joints):
        th, d = (j.theta, j.d + q[i]) if j.is_prismatic else (j.theta + q[i], j.d)
        M = np.eye(4)
        M[:3, :3] = rot('z', th)
        M[2, 3] = d
        Fi = np.eye(4)
        Fi[:3, :3], Fi[0, 3] = rot('x', j.alpha), j.a
        np.testing.assert_allclose(F[i], Fi, atol=1e-15)
        np.testing.assert_allclose(M @ F[i], A[i], atol=1e-12)
    with pytest.raises(ValueError, match='standard DH only'):
        kin.fixed_link_factors(load_robot('panda'))
