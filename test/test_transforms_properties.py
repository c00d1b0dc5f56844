"""Seeded property tests of the transform core over 10,000+ rotations, singular families too."""

import numpy as np
import pytest

from dh_kinematics import transforms as tf
from helpers import (assert_same_rotation_quaternion, random_quaternions, random_rotations,
                     random_transforms, rot)

N = 10_000
TOL = 1e-12


@pytest.fixture(scope='module')
def rotations():
    return random_rotations(np.random.default_rng(20261214), N)


def _singular_families(rng, n=500):
    """Rotations at and near the singularities of every parameterization."""
    out = []
    a, b = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)
    for eps in (0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3):
        for t in (eps, np.pi - eps, -eps):
            out += [rot('z', x) @ rot('y', t) @ rot('z', y) for x, y in zip(a[:40], b[:40])]
            out += [rot('z', x) @ rot('y', np.pi / 2 - t) @ rot('x', y)
                    for x, y in zip(a[:40], b[:40])]
            out += [rot('z', x) @ rot('y', -np.pi / 2 + t) @ rot('x', y)
                    for x, y in zip(a[:40], b[:40])]
            k = rng.normal(size=(40, 3))
            out += list(tf.matrix_from_axis_angle(k, np.full(40, t)))
    return np.array(out)


@pytest.fixture(scope='module')
def singular():
    return _singular_families(np.random.default_rng(7))


def _max_err(A, B):
    return np.abs(np.asarray(A) - np.asarray(B)).max()


@pytest.mark.parametrize('family', ['rotations', 'singular'])
def test_round_trips(family, request):
    R = request.getfixturevalue(family)
    assert _max_err(tf.matrix_from_euler_zyz(tf.euler_zyz_from_matrix(R)), R) < TOL
    assert _max_err(tf.matrix_from_rpy(tf.rpy_from_matrix(R)), R) < TOL
    k, t = tf.axis_angle_from_matrix(R)
    assert _max_err(tf.matrix_from_axis_angle(k, t), R) < TOL
    assert _max_err(np.linalg.norm(k, axis=-1), 1.0) < TOL
    assert _max_err(tf.matrix_from_rotation_vector(tf.rotation_vector_from_matrix(R)), R) < TOL
    assert _max_err(tf.matrix_from_quaternion(tf.quaternion_from_matrix(R)), R) < TOL


def test_angle_ranges(rotations, singular):
    R = np.concatenate([rotations, singular])
    e = tf.euler_zyz_from_matrix(R)
    assert (e[:, 1] >= 0).all() and (e[:, 1] <= np.pi).all()
    rpy = tf.rpy_from_matrix(R)
    assert (np.abs(rpy[:, 1]) <= np.pi / 2 + 1e-15).all()
    k, t = tf.axis_angle_from_matrix(R)
    assert (t >= 0).all() and (t <= np.pi).all()
    q = tf.quaternion_from_matrix(R)
    assert (q[:, 3] >= 0).all()


def test_quaternion_round_trip_and_canonical_sign():
    q = random_quaternions(np.random.default_rng(3), N)
    q2 = tf.quaternion_from_matrix(tf.matrix_from_quaternion(q))
    assert_same_rotation_quaternion(q, q2, atol=TOL)
    np.testing.assert_allclose(q2, tf.quaternion_canonical(q), atol=TOL)


def test_euler_angles_recovered_away_from_singularity():
    rng = np.random.default_rng(11)
    a = np.column_stack([rng.uniform(-3, 3, N), rng.uniform(0.01, np.pi - 0.01, N),
                         rng.uniform(-3, 3, N)])
    np.testing.assert_allclose(tf.euler_zyz_from_matrix(tf.matrix_from_euler_zyz(a)), a,
                               atol=1e-9)
    b = np.column_stack([rng.uniform(-3, 3, N), rng.uniform(-1.5, 1.5, N), rng.uniform(-3, 3, N)])
    np.testing.assert_allclose(tf.rpy_from_matrix(tf.matrix_from_rpy(b)), b, atol=1e-9)


def test_transform_inverse_and_group_properties():
    rng = np.random.default_rng(5)
    T = random_transforms(rng, N)
    Ti = tf.invert_transform(T)
    assert _max_err(Ti @ T, np.broadcast_to(np.eye(4), T.shape)) < TOL
    assert _max_err(T @ Ti, np.broadcast_to(np.eye(4), T.shape)) < TOL
    U = random_transforms(rng, N)
    # (T U)^-1 = U^-1 T^-1, closure, associativity
    assert _max_err(tf.invert_transform(T @ U), tf.invert_transform(U) @ Ti) < TOL
    tf.check_transform(T @ U)
    V = random_transforms(rng, N)
    assert _max_err((T @ U) @ V, T @ (U @ V)) < TOL
    p = rng.normal(size=(N, 3))
    assert _max_err(tf.transform_points(Ti, tf.transform_points(T, p)), p) < TOL
    pos, q = tf.position_quaternion_from_transform(T)
    assert _max_err(tf.transform_from_position_quaternion(pos, q), T) < TOL


def test_rotation_group_properties(rotations):
    R = rotations
    assert (tf.orthonormality_error(R @ R[::-1]) < TOL).all()
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=TOL)
    q = tf.quaternion_from_matrix(R)
    # quaternion product is the matrix product
    assert _max_err(tf.matrix_from_quaternion(tf.quaternion_multiply(q, q[::-1])),
                    R @ R[::-1]) < TOL
    assert _max_err(tf.matrix_from_quaternion(tf.quaternion_conjugate(q)),
                    np.swapaxes(R, 1, 2)) < TOL


def test_slerp_endpoints_and_constant_speed():
    rng = np.random.default_rng(9)
    q0, q1 = random_quaternions(rng, 1000), random_quaternions(rng, 1000)
    assert_same_rotation_quaternion(tf.quaternion_slerp(q0, q1, 0.0), q0)
    assert_same_rotation_quaternion(tf.quaternion_slerp(q0, q1, 1.0), q1)
    mid = tf.quaternion_slerp(q0, q1, 0.5)
    R0, R1, Rm = (tf.matrix_from_quaternion(x) for x in (q0, q1, mid))
    _, a = tf.axis_angle_from_matrix(np.swapaxes(R0, 1, 2) @ Rm)
    _, b = tf.axis_angle_from_matrix(np.swapaxes(Rm, 1, 2) @ R1)
    np.testing.assert_allclose(a, b, atol=1e-9)
    assert_same_rotation_quaternion(tf.quaternion_slerp(q0, q0, 0.3), q0)


def test_slerp_about_one_axis_is_the_angle_interpolated_and_broadcasts():
    """Rotations about z by a and b: slerp at t is the rotation by a + t (b - a) (hand formula).

    On the shorter arc: with |b - a| > pi the other way round, through +-pi. Shapes broadcast
    as numpy's: one q0 against a batch, a (2, 3) batch of t.
    """
    rng = np.random.default_rng(12)
    a, b = rng.uniform(-3.0, 3.0, 200), rng.uniform(-3.0, 3.0, 200)
    t = rng.uniform(0.0, 1.0, 200)

    def about_z(theta):
        return np.stack([np.zeros_like(theta), np.zeros_like(theta), np.sin(theta / 2),
                         np.cos(theta / 2)], axis=-1)
    d = np.remainder(b - a + np.pi, 2 * np.pi) - np.pi          # the shorter way from a to b
    q = tf.quaternion_slerp(about_z(a), about_z(b), t)
    assert_same_rotation_quaternion(q, about_z(a + t * d))
    one = tf.quaternion_slerp(about_z(np.array(0.3)), about_z(b), 0.5)
    assert one.shape == (200, 4)
    assert_same_rotation_quaternion(one, about_z(0.3 + 0.5 * (np.remainder(
        b - 0.3 + np.pi, 2 * np.pi) - np.pi)))
    grid = tf.quaternion_slerp(about_z(np.array(0.0)), about_z(np.array(1.2)),
                               np.linspace(0, 1, 6).reshape(2, 3))
    assert grid.shape == (2, 3, 4)
    assert_same_rotation_quaternion(grid.reshape(-1, 4), about_z(np.linspace(0, 1.2, 6)))


def test_project_to_so3():
    rng = np.random.default_rng(2)
    R = random_rotations(rng, 1000)
    noisy = R + 1e-4 * rng.normal(size=R.shape)
    P = tf.project_to_so3(noisy)
    assert (tf.orthonormality_error(P) < TOL).all()
    assert (np.linalg.det(P) > 0).all()
    assert _max_err(P, R) < 1e-3
    assert _max_err(tf.project_to_so3(R), R) < TOL


BATCH_CASES = [
    ('matrix_from_rot_x', lambda r: r.uniform(-4, 4, 50)),
    ('matrix_from_rot_y', lambda r: r.uniform(-4, 4, 50)),
    ('matrix_from_rot_z', lambda r: r.uniform(-4, 4, 50)),
    ('skew', lambda r: r.normal(size=(50, 3))),
    ('matrix_from_euler_zyz', lambda r: r.uniform(-4, 4, (50, 3))),
    ('euler_zyz_from_matrix', lambda r: random_rotations(r, 50)),
    ('matrix_from_rpy', lambda r: r.uniform(-4, 4, (50, 3))),
    ('rpy_from_matrix', lambda r: random_rotations(r, 50)),
    ('matrix_from_rotation_vector', lambda r: r.normal(size=(50, 3))),
    ('rotation_vector_from_matrix', lambda r: random_rotations(r, 50)),
    ('matrix_from_quaternion', lambda r: random_quaternions(r, 50)),
    ('quaternion_from_matrix', lambda r: random_rotations(r, 50)),
    ('quaternion_conjugate', lambda r: random_quaternions(r, 50)),
    ('invert_transform', lambda r: random_transforms(r, 50)),
    ('project_to_so3', lambda r: random_rotations(r, 50)),
]


@pytest.mark.parametrize('name,make', BATCH_CASES, ids=[c[0] for c in BATCH_CASES])
def test_batch_equals_single_calls(name, make):
    f = getattr(tf, name)
    x = make(np.random.default_rng(1))
    batch = f(x)
    single = np.array([f(xi) for xi in x])
    np.testing.assert_allclose(batch, single, rtol=0, atol=4e-16)
    # a 2-D batch gives the same values as the flat one
    shaped = f(x.reshape((5, 10) + x.shape[1:]))
    np.testing.assert_array_equal(shaped.reshape(batch.shape), batch)


def test_batch_equals_single_two_argument_functions():
    rng = np.random.default_rng(4)
    k, t = rng.normal(size=(50, 3)), rng.uniform(-3, 3, 50)
    np.testing.assert_allclose(tf.matrix_from_axis_angle(k, t),
                               [tf.matrix_from_axis_angle(a, b) for a, b in zip(k, t)],
                               rtol=0, atol=4e-16)
    kb, tb = tf.axis_angle_from_matrix(random_rotations(rng, 50))
    q1, q2 = random_quaternions(rng, 50), random_quaternions(rng, 50)
    np.testing.assert_allclose(tf.quaternion_multiply(q1, q2),
                               [tf.quaternion_multiply(a, b) for a, b in zip(q1, q2)],
                               rtol=0, atol=4e-16)
    T, p = random_transforms(rng, 50), rng.normal(size=(50, 3))
    np.testing.assert_allclose(tf.transform_points(T, p),
                               [tf.transform_points(a, b) for a, b in zip(T, p)],
                               rtol=0, atol=1e-15)
    pos, q = tf.position_quaternion_from_transform(T)
    for i in range(50):
        pi, qi = tf.position_quaternion_from_transform(T[i])
        np.testing.assert_allclose(pos[i], pi, rtol=0, atol=0)
        np.testing.assert_allclose(q[i], qi, rtol=0, atol=4e-16)
