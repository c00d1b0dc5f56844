"""Bad input to the transform core raises ValueError with a message that says what is wrong."""

import numpy as np
import pytest

from dh_kinematics import transforms as tf

NAN = float('nan')


@pytest.mark.parametrize('f,arg,match', [
    (tf.quaternion_from_matrix, np.eye(4), r'expected shape \(\.\.\., 3, 3\), got \(4, 4\)'),
    (tf.euler_zyz_from_matrix, np.ones(3), r'expected shape'),
    (tf.invert_transform, np.eye(3), r'expected shape \(\.\.\., 4, 4\)'),
    (tf.matrix_from_quaternion, [0, 0, 1], r'expected shape \(\.\.\., 4\)'),
    (tf.matrix_from_rpy, [[1, 2]], r'expected shape \(\.\.\., 3\)'),
    (tf.matrix_from_rot_x, 'abc', r'not an array of real numbers'),
    (tf.skew, [1, 2], r'expected shape'),
])
def test_wrong_shape_or_type(f, arg, match):
    with pytest.raises(ValueError, match=match):
        f(arg)


@pytest.mark.parametrize('f,arg', [
    (tf.matrix_from_rot_z, NAN),
    (tf.matrix_from_euler_zyz, [0, np.inf, 0]),
    (tf.matrix_from_quaternion, [0, 0, NAN, 1]),
    (tf.quaternion_from_matrix, np.diag([1, 1, NAN])),
    (tf.rpy_from_matrix, np.full((3, 3), np.inf)),
    (tf.matrix_from_rotation_vector, [NAN, 0, 0]),
    (tf.transform_points, None),
])
def test_nan_and_inf(f, arg):
    if arg is None:
        with pytest.raises(ValueError, match=r'p_1: contains NaN or inf \(first at index'):
            tf.transform_points(np.eye(4), [[0, 0, 0], [1, NAN, 0]])
        return
    with pytest.raises(ValueError, match=r'contains NaN or inf'):
        f(arg)


def test_non_orthogonal_matrix_names_the_defect():
    M = np.eye(3)
    M[0, 0] = 1.01
    with pytest.raises(ValueError, match=r'columns not orthonormal, max \|R\^T R - I\| = 0\.0201'):
        tf.quaternion_from_matrix(M)
    batch = np.stack([np.eye(3)] * 4)
    batch[2, 0, 1] = 0.5
    with pytest.raises(ValueError, match=r'at batch index \(2,\)'):
        tf.axis_angle_from_matrix(batch)


def test_reflection_is_not_a_rotation():
    with pytest.raises(ValueError, match=r'det = -1.*reflection'):
        tf.euler_zyz_from_matrix(np.diag([1.0, 1.0, -1.0]))


def test_transform_last_row():
    T = np.eye(4)
    T[3, 0] = 0.2
    with pytest.raises(ValueError, match=r'last row is \[0\.2, 0\.0, 0\.0, 1\.0\]'):
        tf.invert_transform(T)
    T = np.eye(4)
    T[:3, :3] *= 2
    with pytest.raises(ValueError, match=r'T\[\.\.\., :3, :3\]: not a rotation matrix'):
        tf.check_transform(T)


def test_zero_and_non_unit_quaternions():
    with pytest.raises(ValueError, match=r'not a unit quaternion \(zero quaternion'):
        tf.matrix_from_quaternion([0, 0, 0, 0])
    with pytest.raises(ValueError, match=r'norm 2\b'):
        tf.matrix_from_quaternion([0, 0, 0, 2])
    with pytest.raises(ValueError, match=r'zero quaternion cannot be normalized'):
        tf.quaternion_normalize([0, 0, 0, 0])
    np.testing.assert_allclose(tf.quaternion_normalize([0, 0, 0, 2]), [0, 0, 0, 1])


def test_zero_axis():
    with pytest.raises(ValueError, match=r'zero-length axis .* with a non-zero angle'):
        tf.matrix_from_axis_angle([0, 0, 0], 0.5)
    np.testing.assert_array_equal(tf.matrix_from_axis_angle([0, 0, 0], 0.0), np.eye(3))
    # a non-unit axis is normalized
    np.testing.assert_allclose(tf.matrix_from_axis_angle([0, 0, 5], 0.3),
                               tf.matrix_from_rot_z(0.3), atol=1e-16)


def test_skew_inverse_rejects_non_skew():
    with pytest.raises(ValueError, match=r'not skew-symmetric'):
        tf.vector_from_skew(np.eye(3))
    np.testing.assert_array_equal(tf.vector_from_skew(tf.skew([1, 2, 3])), [1, 2, 3])


def test_projection_rejects_rank_deficient():
    with pytest.raises(ValueError, match=r'rank-deficient'):
        tf.project_to_so3(np.zeros((3, 3)))


def test_compose_needs_a_transform():
    with pytest.raises(ValueError, match=r'at least one'):
        tf.compose_transforms()


@pytest.mark.parametrize('bad', [[0], [6999, 9000], [2047, 2048, 9999], []])
def test_first_bad_transform_of_a_large_batch(bad):
    # the compiled check splits large batches over threads; the answer is still the first
    from dh_kinematics import _native
    T = np.tile(np.eye(4), (10_000, 1, 1))
    for k in bad:
        T[k, 0, 1] = 0.5
    assert _native.first_bad_transform(T, 1e-9) == (min(bad) if bad else -1)
