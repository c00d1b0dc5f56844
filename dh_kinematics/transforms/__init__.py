"""Rotations and homogeneous transforms (Spong, Hutchinson & Vidyasagar, chapter 2).

One function per conversion, named ``<to>_from_<from>``; every function takes one value or a
batch with the batch dimensions in front (``(..., 3, 3)``, ``(..., 4, 4)``, ``(..., 4)``).
Quaternions are (x, y, z, w). Bad input raises ``ValueError`` naming the argument and defect.
"""

from .axis_angle import (
    axis_angle_from_matrix,
    matrix_from_axis_angle,
    matrix_from_rotation_vector,
    rotation_vector_from_matrix,
)
from .euler import (
    euler_zyz_from_matrix,
    matrix_from_euler_zyz,
    matrix_from_rpy,
    rpy_from_matrix,
)
from .homogeneous import (
    compose_transforms,
    invert_transform,
    position_quaternion_from_transform,
    rotation_translation_from_transform,
    transform_from_position_quaternion,
    transform_from_rot_x,
    transform_from_rot_y,
    transform_from_rot_z,
    transform_from_rotation_translation,
    transform_from_translation,
    transform_points,
)
from .quaternions import (
    check_unit_quaternion,
    matrix_from_quaternion,
    quaternion_canonical,
    quaternion_conjugate,
    quaternion_from_matrix,
    quaternion_multiply,
    quaternion_normalize,
    quaternion_rotate_vector,
    quaternion_slerp,
)
from .rotations import (
    compose_about_current_frame,
    compose_about_fixed_frame,
    matrix_from_rot_x,
    matrix_from_rot_y,
    matrix_from_rot_z,
    project_to_so3,
    similarity_transform,
    skew,
    vector_from_skew,
)
from .validation import (
    as_array,
    check_rotation_matrix,
    check_transform,
    orthonormality_error,
)

__all__ = [
    'as_array', 'axis_angle_from_matrix', 'check_rotation_matrix', 'check_transform',
    'check_unit_quaternion', 'compose_about_current_frame', 'compose_about_fixed_frame',
    'compose_transforms', 'euler_zyz_from_matrix', 'invert_transform', 'matrix_from_axis_angle',
    'matrix_from_euler_zyz', 'matrix_from_quaternion', 'matrix_from_rot_x', 'matrix_from_rot_y',
    'matrix_from_rot_z', 'matrix_from_rotation_vector', 'matrix_from_rpy',
    'orthonormality_error', 'position_quaternion_from_transform', 'project_to_so3',
    'quaternion_canonical', 'quaternion_conjugate', 'quaternion_from_matrix',
    'quaternion_multiply', 'quaternion_normalize', 'quaternion_rotate_vector',
    'quaternion_slerp', 'rotation_translation_from_transform', 'rotation_vector_from_matrix',
    'rpy_from_matrix', 'similarity_transform', 'skew', 'transform_from_position_quaternion',
    'transform_from_rot_x', 'transform_from_rot_y', 'transform_from_rot_z',
    'transform_from_rotation_translation', 'transform_from_translation', 'transform_points',
    'vector_from_skew',
]
