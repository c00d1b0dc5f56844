"""Chapter 2 of Spong, Hutchinson & Vidyasagar: every worked example and checkable number."""

import numpy as np
import pytest

from dh_kinematics import transforms as tf
from helpers import rot

DEG = np.pi / 180.0
S3 = np.sqrt(3.0)


@pytest.mark.parametrize('t', [0.0, 30 * DEG, -1.2, np.pi, 7.0])
def test_basic_rotation_matrices_eq_2_2_2_6_2_7(t):
    c, s = np.cos(t), np.sin(t)
    np.testing.assert_array_equal(tf.matrix_from_rot_z(t), [[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_array_equal(tf.matrix_from_rot_x(t), [[1, 0, 0], [0, c, -s], [0, s, c]])
    np.testing.assert_array_equal(tf.matrix_from_rot_y(t), [[c, 0, s], [0, 1, 0], [-s, 0, c]])


def test_basic_rotation_properties_eq_2_3_to_2_5():
    for f in (tf.matrix_from_rot_x, tf.matrix_from_rot_y, tf.matrix_from_rot_z):
        np.testing.assert_array_equal(f(0.0), np.eye(3))                           # (2.3)
        np.testing.assert_allclose(f(0.3) @ f(1.1), f(1.4), atol=1e-15)            # (2.4)
        np.testing.assert_allclose(np.linalg.inv(f(0.7)), f(-0.7), atol=1e-15)     # (2.5)


def test_example_2_1_rotation_about_z0():
    t = 0.4
    x1, y1 = np.array([np.cos(t), np.sin(t), 0]), np.array([-np.sin(t), np.cos(t), 0])
    R = np.column_stack([x1, y1, [0, 0, 1]])  # columns: x1, y1, z1 in frame 0 (sec. 2.2)
    np.testing.assert_allclose(tf.matrix_from_rot_z(t), R, atol=1e-16)


def test_example_2_2_is_a_rotation():
    r = 1 / np.sqrt(2)
    R = np.array([[r, r, 0], [0, 0, 1], [r, -r, 0]])                              # (2.8)
    tf.check_rotation_matrix(R)
    assert np.isclose(np.linalg.det(R), 1.0)


def test_example_2_3_rotating_a_vector_eq_2_10():
    v = np.array([0.0, 1.0, 1.0])
    np.testing.assert_allclose(tf.matrix_from_rot_y(np.pi / 2) @ v, [1.0, 1.0, 0.0], atol=1e-15)


def test_example_2_4_similarity_transform_eq_2_12():
    R_0_1 = tf.matrix_from_rot_x(0.3) @ tf.matrix_from_rot_z(1.0)
    A = tf.matrix_from_rot_z(0.5)
    B = tf.similarity_transform(A, R_0_1)
    np.testing.assert_allclose(B, R_0_1.T @ A @ R_0_1, atol=1e-15)
    v1 = np.array([0.2, -0.4, 0.9])  # the same map applied in either frame
    np.testing.assert_allclose(R_0_1 @ (B @ v1), A @ (R_0_1 @ v1), atol=1e-15)


@pytest.mark.parametrize('phi,theta', [(0.3, 1.1), (-2.0, 0.4)])
def test_examples_2_5_and_2_6_current_frame_order_eq_2_18_2_19(phi, theta):
    cf, sf, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    R = tf.compose_about_current_frame(tf.matrix_from_rot_y(phi), tf.matrix_from_rot_z(theta))
    np.testing.assert_allclose(R, [[cf * ct, -cf * st, sf], [st, ct, 0],
                                   [-sf * ct, sf * st, cf]], atol=1e-15)              # (2.18)
    R2 = tf.compose_about_current_frame(tf.matrix_from_rot_z(theta), tf.matrix_from_rot_y(phi))
    np.testing.assert_allclose(R2, [[ct * cf, -st, ct * sf], [st * cf, ct, st * sf],
                                    [-sf, 0, cf]], atol=1e-15)                        # (2.19)
    assert not np.allclose(R, R2)


def test_example_2_7_fixed_frame_eq_2_21():
    phi, theta = 0.6, -0.9
    R = tf.compose_about_fixed_frame(tf.matrix_from_rot_y(phi), tf.matrix_from_rot_z(theta))
    np.testing.assert_allclose(R, rot('z', theta) @ rot('y', phi), atol=1e-15)


def test_example_2_8_mixed_sequence_eq_2_24():
    th, ph, al, be, de = 0.1, 0.2, 0.3, 0.4, 0.5
    R = tf.matrix_from_rot_x(th)                                     # 1. current x
    R = tf.compose_about_current_frame(R, tf.matrix_from_rot_z(ph))  # 2. current z
    R = tf.compose_about_fixed_frame(R, tf.matrix_from_rot_z(al))    # 3. fixed z
    R = tf.compose_about_current_frame(R, tf.matrix_from_rot_y(be))  # 4. current y
    R = tf.compose_about_fixed_frame(R, tf.matrix_from_rot_x(de))    # 5. fixed x
    want = rot('x', de) @ rot('z', al) @ rot('x', th) @ rot('z', ph) @ rot('y', be)
    np.testing.assert_allclose(R, want, atol=1e-15)


def test_euler_zyz_closed_form_eq_2_27():
    a = np.array([0.3, 1.2, -2.1])
    np.testing.assert_allclose(tf.matrix_from_euler_zyz(a),
                               rot('z', a[0]) @ rot('y', a[1]) @ rot('z', a[2]), atol=1e-15)


def test_euler_zyz_inverse_branch_eq_2_29_2_31_2_32():
    R = rot('z', 0.3) @ rot('y', 1.2) @ rot('z', -2.1)
    phi, theta, psi = tf.euler_zyz_from_matrix(R)
    r = R
    # the book's formulas, atan2(x, y) = np.arctan2(y, x)
    assert theta == pytest.approx(np.arctan2(np.sqrt(1 - r[2, 2] ** 2), r[2, 2]), abs=1e-14)
    assert phi == pytest.approx(np.arctan2(r[1, 2], r[0, 2]), abs=1e-14)
    assert psi == pytest.approx(np.arctan2(r[2, 1], -r[2, 0]), abs=1e-14)
    np.testing.assert_allclose([phi, theta, psi], [0.3, 1.2, -2.1], atol=1e-14)


def test_euler_zyz_singular_cases_eq_2_36_2_38():
    R0 = rot('z', 0.5) @ rot('z', 0.7)                       # theta = 0: only phi + psi
    phi, theta, psi = tf.euler_zyz_from_matrix(R0)
    assert (phi, theta) == (0.0, 0.0)
    assert psi == pytest.approx(1.2, abs=1e-15)              # phi + psi = atan2(r11, r21)
    Rpi = rot('z', 0.5) @ rot('y', np.pi) @ rot('z', 0.2)    # theta = pi: only phi - psi
    phi, theta, psi = tf.euler_zyz_from_matrix(Rpi)
    assert phi == 0.0 and theta == pytest.approx(np.pi, abs=1e-15)
    assert phi - psi == pytest.approx(np.arctan2(-Rpi[0, 1], -Rpi[0, 0]), abs=1e-14)  # (2.38)
    np.testing.assert_allclose(tf.matrix_from_euler_zyz([phi, theta, psi]), Rpi, atol=1e-15)


def test_rpy_closed_form_eq_2_39():
    roll, pitch, yaw = 0.4, -0.7, 2.5
    R = tf.matrix_from_rpy([roll, pitch, yaw])
    np.testing.assert_allclose(R, rot('z', yaw) @ rot('y', pitch) @ rot('x', roll), atol=1e-15)
    np.testing.assert_allclose(tf.rpy_from_matrix(R), [roll, pitch, yaw], atol=1e-14)


def test_rodrigues_eq_2_46_equals_similarity_form_eq_2_41():
    al, be, t = 0.7, 1.1, 0.9
    k = np.array([np.cos(al) * np.sin(be), np.sin(al) * np.sin(be), np.cos(be)])  # (2.42-2.45)
    R41 = rot('z', al) @ rot('y', be) @ rot('z', t) @ rot('y', -be) @ rot('z', -al)
    np.testing.assert_allclose(tf.matrix_from_axis_angle(k, t), R41, atol=1e-15)


def test_example_2_9_axis_angle_eq_2_51_to_2_53():
    R = tf.matrix_from_rot_x(60 * DEG) @ tf.matrix_from_rot_y(30 * DEG) @ \
        tf.matrix_from_rot_z(90 * DEG)
    printed = np.array([[0, -S3 / 2, 0.5], [0.5, -S3 / 4, -0.75], [S3 / 2, 0.25, S3 / 4]])
    np.testing.assert_allclose(R, printed, atol=1e-15)                               # (2.51)
    assert np.trace(R) == pytest.approx(0.0, abs=1e-15)
    k, theta = tf.axis_angle_from_matrix(R)
    assert theta == pytest.approx(120 * DEG, abs=1e-15)                               # (2.52)
    k53 = np.array([1 / S3, 1 / (2 * S3) - 0.5, 1 / (2 * S3) + 0.5])                 # (2.53)
    np.testing.assert_allclose(k, k53, atol=1e-15)
    # (2.53) as printed is a unit vector only up to the book's rounding? It is exactly unit:
    assert np.linalg.norm(k53) == pytest.approx(1.0, abs=1e-15)
    # problem 2-20: R_{k,theta} of (2.46) with (2.52), (2.53) is R of (2.51)
    np.testing.assert_allclose(tf.matrix_from_axis_angle(k53, 120 * DEG), printed, atol=1e-15)
    np.testing.assert_allclose(tf.rotation_vector_from_matrix(R), 120 * DEG * k53,
                               atol=1e-15)                                            # (2.54)


def test_axis_angle_sign_ambiguity_eq_2_50():
    k = np.array([0.2, -0.5, 0.8])
    np.testing.assert_allclose(tf.matrix_from_axis_angle(k, 0.8),
                               tf.matrix_from_axis_angle(-k, -0.8), atol=1e-15)


def test_rigid_motion_composition_eq_2_58_to_2_62():
    R01, d01 = rot('x', 0.3) @ rot('z', 1.0), np.array([1.0, 2.0, -0.5])
    R12, d12 = rot('y', -0.4), np.array([0.3, 0.0, 0.7])
    T02 = tf.compose_transforms(tf.transform_from_rotation_translation(R01, d01),
                                tf.transform_from_rotation_translation(R12, d12))
    np.testing.assert_allclose(T02[:3, :3], R01 @ R12, atol=1e-15)                    # (2.60)
    np.testing.assert_allclose(T02[:3, 3], d01 + R01 @ d12, atol=1e-15)               # (2.61)
    p2 = np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(tf.transform_points(T02, p2),
                               R01 @ R12 @ p2 + R01 @ d12 + d01, atol=1e-15)          # (2.58)


def test_inverse_transform_eq_2_64():
    R, d = rot('z', 0.9) @ rot('x', -0.3), np.array([0.5, -1.5, 2.0])
    T = tf.transform_from_rotation_translation(R, d)
    Ti = tf.invert_transform(T)
    np.testing.assert_array_equal(Ti[:3, :3], R.T)
    np.testing.assert_allclose(Ti[:3, 3], -R.T @ d, atol=1e-15)
    np.testing.assert_array_equal(Ti[3], [0, 0, 0, 1])
    np.testing.assert_allclose(Ti @ T, np.eye(4), atol=1e-15)
    np.testing.assert_allclose(Ti, np.linalg.inv(T), atol=1e-14)


def test_basic_homogeneous_transforms_eq_2_68_to_2_70():
    a = 0.35
    T = tf.transform_from_translation([a, 0, 0])
    np.testing.assert_array_equal(T, [[1, 0, 0, a], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    c, s = np.cos(a), np.sin(a)
    np.testing.assert_array_equal(tf.transform_from_rot_x(a),
                                  [[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(tf.transform_from_rot_y(a),
                                  [[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(tf.transform_from_rot_z(a),
                                  [[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def test_example_2_10():
    alpha, b, d, theta = 0.7, 0.4, 1.3, -0.5
    H = tf.compose_transforms(tf.transform_from_rot_x(alpha), tf.transform_from_translation(
        [b, 0, 0]), tf.transform_from_translation([0, 0, d]), tf.transform_from_rot_z(theta))
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    printed = [[ct, -st, 0, b], [ca * st, ca * ct, -sa, -d * sa],
               [sa * st, sa * ct, ca, d * ca], [0, 0, 0, 1]]
    np.testing.assert_allclose(H, printed, atol=1e-15)


def test_quaternion_problems_2_27_to_2_34():
    n, t = np.array([2.0, -1.0, 0.5]) / np.linalg.norm([2.0, -1.0, 0.5]), 1.3
    q = np.append(n * np.sin(t / 2), np.cos(t / 2))                 # (2-27), x y z w order
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    R = tf.matrix_from_quaternion(q)                                 # (2-28)
    np.testing.assert_allclose(R, tf.matrix_from_axis_angle(n, t), atol=1e-15)
    np.testing.assert_allclose(tf.quaternion_from_matrix(R), q, atol=1e-15)  # (2-29)
    p = np.array([0.3, 0.1, -0.2, 0.9]) / np.linalg.norm([0.3, 0.1, -0.2, 0.9])
    z = tf.quaternion_multiply(q, p)                                 # (2-30)
    x0, x, y0, y = q[3], q[:3], p[3], p[:3]
    np.testing.assert_allclose(z, np.append(x0 * y + y0 * x + np.cross(x, y), x0 * y0 - x @ y),
                               atol=1e-15)
    np.testing.assert_allclose(tf.matrix_from_quaternion(z), R @ tf.matrix_from_quaternion(p),
                               atol=1e-15)
    identity = np.array([0.0, 0.0, 0.0, 1.0])                        # (2-31)
    np.testing.assert_allclose(tf.quaternion_multiply(q, identity), q, atol=1e-16)
    np.testing.assert_allclose(tf.quaternion_multiply(identity, q), q, atol=1e-16)
    np.testing.assert_allclose(tf.quaternion_multiply(tf.quaternion_conjugate(q), q),
                               identity, atol=1e-15)                 # (2-32)
    v = np.array([0.4, -1.0, 2.0])                                   # (2-33)
    np.testing.assert_allclose(tf.quaternion_rotate_vector(q, v), R @ v, atol=1e-15)
    T, pt = np.array([1.0, 2.0, 3.0]), np.array([0.1, 0.2, 0.3])     # (2.73)
    H = tf.transform_from_position_quaternion(T, q)
    np.testing.assert_allclose(tf.transform_points(H, pt), tf.quaternion_rotate_vector(q, pt) + T,
                               atol=1e-15)


def test_problem_2_35_translation_then_rotation_then_fixed_translation():
    H = tf.compose_transforms(tf.transform_from_translation([3, 0, 0]),
                              tf.transform_from_rot_z(np.pi / 2))
    H = tf.compose_transforms(tf.transform_from_translation([0, 1, 0]), H)  # fixed y
    np.testing.assert_allclose(H[:3, 3], [3, 1, 0], atol=1e-15)
    np.testing.assert_allclose(H[:3, :3], rot('z', np.pi / 2), atol=1e-15)
