"""The transforms area of the native extension (``native/bind/bind_transforms.cpp``).

Batches (N, ...) in, ((N, ...) out, index of the first element failing its check or -1) out;
the documented, checked interface is :mod:`dh_kinematics.transforms`.
"""

from .._native import (axis_angle_from_matrix, euler_zyz_from_matrix, first_bad_transform,
                       invert_transform, matrix_from_axis_angle, matrix_from_euler_zyz,
                       matrix_from_quaternion, quaternion_from_matrix, quaternion_slerp,
                       transform_ok, transforms_along_segments)

__all__ = ['axis_angle_from_matrix', 'euler_zyz_from_matrix', 'first_bad_transform',
           'invert_transform', 'matrix_from_axis_angle', 'matrix_from_euler_zyz',
           'matrix_from_quaternion', 'quaternion_from_matrix', 'quaternion_slerp', 'transform_ok',
           'transforms_along_segments']
