"""Conversions between ROS messages and the core's arrays (REP 103: x, y, z, w quaternions)."""

import math

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Pose, TransformStamped
import numpy as np

from ..transforms.homogeneous import position_quaternion_from_transform
from ..transforms.quaternions import matrix_from_quaternion
from ..transforms.validation import UNIT_NORM_TOL


def pose_from_matrix(T):
    """Return a geometry_msgs/Pose for a 4 x 4 transform."""
    msg = Pose()
    set_pose_fields([msg], np.asarray(T)[None])
    return msg


def set_pose_fields(poses, T):
    """Write the transforms T (k, 4, 4) into k existing Pose messages (one batch conversion)."""
    p, q = position_quaternion_from_transform(T, check=False)
    for pose, pi, qi in zip(poses, p.tolist(), q.tolist()):
        pos, o = pose.position, pose.orientation
        pos.x, pos.y, pos.z = pi
        o.x, o.y, o.z, o.w = qi


def set_transform_fields(transforms, T, stamp):
    """Write T (k, 4, 4) and the stamp into k existing TransformStamped messages."""
    p, q = position_quaternion_from_transform(T, check=False)
    for t, pi, qi in zip(transforms, p.tolist(), q.tolist()):
        t.header.stamp = stamp
        tr, r = t.transform.translation, t.transform.rotation
        tr.x, tr.y, tr.z = pi
        r.x, r.y, r.z, r.w = qi


def transform_stamped(T, parent, child, stamp):
    """Return a TransformStamped of child in parent (``stamp`` None: zero, set later)."""
    msg = TransformStamped()
    msg.header.frame_id = parent
    msg.child_frame_id = child
    set_transform_fields([msg], np.asarray(T)[None], stamp if stamp is not None else Time())
    return msg


def matrix_from_pose(pose, field='pose'):
    """Return the 4 x 4 transform of a geometry_msgs/Pose; ValueError names a bad field.

    The quaternion must have unit norm within 1e-6: a non-unit quaternion usually means a
    wrong field order or uninitialised orientation, and is rejected, not normalized.
    """
    p = [pose.position.x, pose.position.y, pose.position.z]
    q = [pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w]
    for name, v in zip(('position.x', 'position.y', 'position.z'), p):
        if not math.isfinite(v):
            raise ValueError(f'{field}.{name} is {v}')
    for name, v in zip(('x', 'y', 'z', 'w'), q):
        if not math.isfinite(v):
            raise ValueError(f'{field}.orientation.{name} is {v}')
    n = math.sqrt(sum(v * v for v in q))
    if abs(n - 1.0) > UNIT_NORM_TOL:
        raise ValueError(f'{field}.orientation is not a unit quaternion (x, y, z, w) = '
                         f'({q[0]:g}, {q[1]:g}, {q[2]:g}, {q[3]:g}), norm {n:.9g}')
    T = np.eye(4)
    T[:3, :3] = matrix_from_quaternion(q, check=False)
    T[:3, 3] = p
    return T


def seconds_from_time(t: Time):
    """Return a builtin_interfaces/Time as float seconds."""
    return t.sec + t.nanosec * 1e-9


def seconds_from_duration(d: Duration):
    """Return a builtin_interfaces/Duration as float seconds (nanoseconds kept exactly)."""
    return d.sec + d.nanosec * 1e-9
