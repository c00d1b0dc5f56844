"""The streamed output layout and its values, without ROS: checked against the core's FK."""

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.outputs import output_layout, output_values, output_values_batch
from dh_kinematics.robot_yaml import load_robot, shipped_robots
from dh_kinematics.transforms import matrix_from_quaternion
from helpers import rot


def _T(row):
    T = np.eye(4)
    T[:3, :3] = matrix_from_quaternion(row[3:])
    T[:3, 3] = row[:3]
    return T


@pytest.mark.parametrize('name', shipped_robots())
def test_values_are_A_i_the_urdf_links_and_T_i_0(name):
    r = load_robot(name)
    layout = output_layout(r, 'p/')
    q = np.random.default_rng(9).uniform(np.maximum(r.lower, -3), np.minimum(r.upper, 3))
    tf, poses = output_values(layout, q)
    A, T_all = kin.link_transforms(r, q), kin.forward_kinematics(r, q)
    per = 1 if r.modified else 2
    assert tf.shape == (per * r.n, 7) and poses.shape == (len(T_all) - 1, 7)
    assert list(layout.tf_joint) == [i for i in range(r.n) for _ in range(per)]
    assert layout.base == 'p/' + r.base_frame and layout.poses[-1] == 'p/' + r.frame_names[-1]
    assert (tf[:, 6] >= 0).all() and (poses[:, 6] >= 0).all()      # REP 103: w >= 0
    for i, j in enumerate(r.joints):
        assert layout.tf[per * i] == ('p/' + r.frame_names[i], 'p/' + r.frame_names[i + 1])
        np.testing.assert_allclose(_T(tf[per * i]), A[i], atol=1e-12)
        if per == 2:
            # motion link: Rot_{z,theta} Trans_{z,d}, written from the row by hand
            th, d = (j.theta, j.d + q[i]) if j.is_prismatic else (j.theta + q[i], j.d)
            M = np.eye(4)
            M[:3, :3], M[2, 3] = rot('z', th), d
            assert layout.tf[2 * i + 1] == ('p/' + r.frame_names[i], f'p/{j.frame}_joint')
            np.testing.assert_allclose(_T(tf[2 * i + 1]), M, atol=1e-12)
    for row, T in zip(poses, T_all[1:]):
        np.testing.assert_allclose(_T(row), T, atol=1e-12)


def test_static_frames():
    r = load_robot('ur5e')
    static = output_layout(r, 'x/').static
    assert [(p, c) for p, c, _ in static] == [('x/wrist_3_link', 'x/tool0')]
    np.testing.assert_array_equal(static[0][2], r.T_n_tool)
    assert output_layout(load_robot('stanford_arm')).static == ()


@pytest.mark.parametrize('name', ['ur5e', 'iiwa14', 'stanford_arm'])
def test_batch_values_are_the_single_values_bit_for_bit(name):
    r = load_robot(name)
    layout = output_layout(r)
    Q = np.random.default_rng(4).uniform(np.maximum(r.lower, -3), np.minimum(r.upper, 3),
                                         (700, r.n))          # above the threads' threshold
    tf, poses = output_values_batch(layout, Q)
    for k in (0, 1, 350, 699):
        one_tf, one_poses = output_values(layout, Q[k])
        np.testing.assert_array_equal(tf[k], one_tf)
        np.testing.assert_array_equal(poses[k], one_poses)
    with pytest.raises(ValueError, match=r'Q: expected shape \(N, '):
        output_values_batch(layout, Q[0])
