"""Straight-line interpolation between poses: position along the line, rotation by slerp.

The steps are MoveIt's (``CartesianInterpolator::computeCartesianPath``): a segment from pose
T_a to T_b of length d and rotation angle theta takes floor(d / max_step) + 1 steps (or
floor(theta / max_rotation_step) + 1, whichever is more), at least ``min_steps``; step i of s
is the pose with p = (1 - i/s) p_a + (i/s) p_b and the quaternion slerp(q_a, q_b, i/s) on the
shorter arc (:func:`~dh_kinematics.transforms.quaternion_slerp`'s kernel,
``native/transforms.hpp``).
"""

from typing import NamedTuple

import numpy as np

from ..ik.pose_error import pose_error
from ..kernels import transforms as _k
from ..transforms.homogeneous import position_quaternion_from_transform

#: The most interpolated steps one path may have (a clear error beyond: raise max_step).
MAX_PATH_STEPS = 200_000


class CartesianSteps(NamedTuple):
    """The interpolated targets of a path: ``T`` (K, 4, 4), ``segment`` (K,) and ``steps``.

    ``segment[k]`` is the waypoint step k leads to; ``steps[s]`` is the number of steps of
    segment s (its last step is waypoint s itself).
    """

    T: np.ndarray
    segment: np.ndarray
    steps: np.ndarray


def cartesian_steps(T_start: np.ndarray, waypoints: np.ndarray, max_step: float,
                    max_rotation_step: float = 0.0, min_steps: int = 1) -> CartesianSteps:
    """Return the poses of straight lines from T_start through each waypoint in turn.

    Parameters
    ----------
    T_start : ndarray, shape (4, 4)
        The start pose (not among the steps).
    waypoints : ndarray, shape (W, 4, 4)
        Poses in the same frame, validated homogeneous transforms.
    max_step : float
        The longest step in position (m), > 0.
    max_rotation_step : float
        The largest step in rotation (rad); 0 for none.
    min_steps : int
        The fewest steps per segment (MoveIt: 10 when a relative jump threshold is set).

    """
    if len(waypoints) > MAX_PATH_STEPS:
        raise ValueError(f'waypoints: {len(waypoints)} poses, more than {MAX_PATH_STEPS} steps')
    ends = np.concatenate([T_start[None], waypoints])
    p, q = position_quaternion_from_transform(ends, check=False)
    _, length, angle = pose_error(ends[:-1], ends[1:])
    n = np.floor(length / max_step)
    if max_rotation_step > 0.0:
        n = np.maximum(n, np.floor(angle / max_rotation_step))
    n = np.maximum(n + 1.0, float(min_steps))
    total = float(n.sum())
    if not total <= MAX_PATH_STEPS:
        raise ValueError(f'max_step = {max_step:g}: the path needs {total:.0f} steps, more '
                         f'than {MAX_PATH_STEPS}; take a larger max_step or fewer waypoints')
    steps = n.astype(np.int64)
    segment = np.repeat(np.arange(len(waypoints)), steps)
    T = _k.transforms_along_segments(np.ascontiguousarray(p), np.ascontiguousarray(q), steps)
    return CartesianSteps(T, segment, steps)
