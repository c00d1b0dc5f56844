"""Kinematic constraints on an IK solution, decided as MoveIt's kinematic_constraints decide.

A constraint looks at the frames of one configuration (``forward_kinematics(robot, q)``:
T_0^0 .. T_n^0, then the tool, indexed as ``robot.frame_names``):

- :class:`PositionConstraint`: the point ``offset`` of frame ``link`` lies in one of its
  regions (boxes, spheres, cylinders, each with its pose), MoveIt's PositionConstraint;
- :class:`OrientationConstraint`: frame ``link``'s rotation is within the tolerances of
  ``R`` about each axis, as XYZ Euler angles or a rotation vector of R^T R_link, MoveIt's
  OrientationConstraint (its singular-pitch rule and angle wrapping included).

A constraint's ``link`` and its own ``frame`` are each a frame index into those frames, a
fixed 4 x 4 pose in the base frame (a world frame), or a function of one configuration's frames
returning one (another link); ``frame`` None is the base. Every test takes frames of any
batch shape, (..., F, 4, 4), and answers for each configuration. :func:`first_satisfying`
picks, among an IK call's solutions in their order, the first that meets every one.
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional, Sequence, Tuple, Union

import numpy as np

from ..kinematics import forward_kinematics
from ..robot import Robot

#: MoveIt's slack on every bound (std::numeric_limits<double>::epsilon()).
EPS = np.finfo(float).eps


@dataclass(frozen=True)
class Region:
    """A solid in the constraint's frame, centred at ``T`` (4, 4).

    ``kind`` 'box' (dims x, y, z), 'sphere' (radius) or 'cylinder' (height, radius; axis z).
    """

    kind: str
    dims: Tuple[float, ...]
    T: np.ndarray

    def contains(self, p):
        """Return where the points p (..., 3), in the constraint's frame, lie inside: (...)."""
        T = self.T
        v = (np.asarray(p, dtype=float) - T[:3, 3]) @ T[:3, :3]     # R^T (p - t), row-wise
        if self.kind == 'box':
            return np.all(np.abs(v) <= 0.5 * np.asarray(self.dims), axis=-1)
        if self.kind == 'sphere':
            return np.einsum('...i,...i->...', v, v) <= self.dims[0] ** 2
        height, radius = self.dims
        return (np.abs(v[..., 2]) <= 0.5 * height) & \
            (v[..., 0] ** 2 + v[..., 1] ** 2 <= radius ** 2)


@dataclass(frozen=True)
class PositionConstraint:
    """Frame ``link``'s point ``offset`` (3,) in one of ``regions``; ``name`` names it."""

    name: str
    link: 'Frame'
    offset: np.ndarray
    regions: Tuple[Region, ...]
    frame: Optional['Frame'] = None

    def satisfied(self, T_all):
        """Return whether each configuration of frames ``T_all`` (..., F, 4, 4) meets it."""
        T_all = np.asarray(T_all, dtype=float)
        T_frame, T_link = _pose(T_all, self.frame), _pose(T_all, self.link)
        p_base = T_link[..., :3, :3] @ self.offset + T_link[..., :3, 3]
        p = np.einsum('...ji,...j->...i', T_frame[..., :3, :3], p_base - T_frame[..., :3, 3])
        return np.logical_or.reduce([r.contains(p) for r in self.regions])


@dataclass(frozen=True)
class OrientationConstraint:
    """Frame ``link``'s rotation within ``tolerances`` (x, y, z) of ``R`` (3, 3)."""

    name: str
    link: 'Frame'
    R: np.ndarray
    tolerances: Tuple[float, float, float]
    rotation_vector: bool = False
    frame: Optional['Frame'] = None

    def errors(self, T_all):
        """Return the (x, y, z) errors MoveIt compares with the tolerances: (..., 3)."""
        T_all = np.asarray(T_all, dtype=float)
        R_desired = _pose(T_all, self.frame)[..., :3, :3] @ self.R
        diff = np.swapaxes(R_desired, -1, -2) @ _pose(T_all, self.link)[..., :3, :3]
        if self.rotation_vector:
            return np.abs(_rotation_vector(diff))
        xyz, regular = _xyz_euler(diff)
        # singular: roll and yaw merged; above the z tolerance, taken as a pure yaw
        as_yaw = ~regular & (_abs_angle(xyz[..., 0]) > self.tolerances[2] + EPS)
        yawed = np.stack([np.zeros_like(xyz[..., 0]), xyz[..., 1], xyz[..., 0]], axis=-1)
        return _abs_angle(np.where(as_yaw[..., None], yawed, xyz))

    def satisfied(self, T_all):
        """Return whether each configuration of frames ``T_all`` (..., F, 4, 4) meets it."""
        return np.all(self.errors(T_all) < np.asarray(self.tolerances) + EPS, axis=-1)


#: A frame of a configuration: an index into its frames, a fixed pose, or a function of them.
Frame = Union[int, np.ndarray, Callable[[np.ndarray], np.ndarray]]


def _pose(T_all, frame):
    """Return frame ``frame`` of the frames T_all (..., F, 4, 4): (..., 4, 4)."""
    if frame is None:
        return np.broadcast_to(np.eye(4), T_all.shape[:-3] + (4, 4))
    if isinstance(frame, (int, np.integer)):
        return T_all[..., frame, :, :]
    if not callable(frame):
        return np.broadcast_to(np.asarray(frame, dtype=float), T_all.shape[:-3] + (4, 4))
    if T_all.ndim == 3:
        return np.asarray(frame(T_all), dtype=float)
    flat = T_all.reshape((-1,) + T_all.shape[-3:])
    return np.array([frame(T) for T in flat], dtype=float).reshape(T_all.shape[:-3] + (4, 4))


def _abs_angle(a):
    """Return |a| wrapped into [0, pi] (MoveIt's normalizeAbsoluteAngle)."""
    r = np.fmod(np.abs(a), 2 * math.pi)
    return np.minimum(2 * math.pi - r, r)


def _xyz_euler(R):
    """Return (intrinsic x-y-z angles (..., 3), not singular (...)) of R (..., 3, 3).

    As MoveIt's calcEulerAngles.
    """
    R00, R01, R02 = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    R10, R11, R12 = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    R20, R21, R22 = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    rsum = np.sqrt((R00 ** 2 + R01 ** 2 + R12 ** 2 + R22 ** 2) / 2)
    beta = np.arctan2(R02, rsum)
    regular = rsum > 4 * EPS
    singular_alpha = np.where(R02 > 0, np.arctan2(R10 + R21, R11 - R20),
                              np.arctan2(R21 - R10, R11 + R20))
    alpha = np.where(regular, np.arctan2(-R12, R22), singular_alpha)
    gamma = np.where(regular, np.arctan2(-R01, R00), 0.0)
    return np.stack([alpha, beta, gamma], axis=-1), regular


def _rotation_vector(R):
    from ..transforms.axis_angle import rotation_vector_from_matrix
    return rotation_vector_from_matrix(R, check=False)


def meeting(robot: Robot, Q: np.ndarray, constraints: Sequence) -> np.ndarray:
    """Return (..., C) bool: whether each configuration Q (..., n) meets each constraint."""
    T_all = forward_kinematics(robot, Q)
    return np.stack([np.asarray(c.satisfied(T_all), dtype=bool) for c in constraints], axis=-1)


def first_satisfying(robot: Robot, solutions: Sequence[np.ndarray], within: Sequence[bool],
                     constraints: Sequence) -> Tuple[Optional[int], str]:
    """Return (index of the first solution within the limits meeting every constraint, '').

    (None, why) when there is none: the constraints no solution meets, or those met only
    apart (each by some solution, never all by one).
    """
    ok = np.asarray(within, dtype=bool)
    if not ok.any():
        return None, 'no solution within the joint limits'
    passed = meeting(robot, np.asarray(solutions, dtype=float)[ok], constraints)
    every = np.flatnonzero(passed.all(axis=1))
    if len(every):
        return int(np.flatnonzero(ok)[every[0]]), ''
    met = passed.any(axis=0)
    never = [c.name for c, m in zip(constraints, met) if not m]
    if never:
        return None, 'no solution meets ' + ', '.join(never)
    return None, 'no solution meets ' + ' and '.join(c.name for c in constraints) + ' together'
