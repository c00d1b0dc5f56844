"""Kinematic constraints on an IK solution, decided as MoveIt's kinematic_constraints decide.

A constraint looks at the frames of one configuration (``forward_kinematics(robot, q)``:
T_0^0 .. T_n^0, then the tool, indexed as ``robot.frame_names``):

- :class:`PositionConstraint`: the point ``offset`` of frame ``link`` lies in one of its
  regions (boxes, spheres, cylinders, each with its pose), MoveIt's PositionConstraint;
- :class:`OrientationConstraint`: frame ``link``'s rotation is within the tolerances of
  ``R`` about each axis, as XYZ Euler angles or a rotation vector of R^T R_link, MoveIt's
  OrientationConstraint (its singular-pitch rule and angle wrapping included).

A constraint's ``link`` and its own ``frame`` are each a frame index into those frames or a
function of them returning a 4 x 4 pose in the base frame (another link, a world frame);
``frame`` None is the base. :func:`first_satisfying` picks, among an IK call's solutions in
their order, the first that meets every one.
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
        """Return True where the point p (3,), in the constraint's frame, lies inside."""
        T = self.T
        v = T[:3, :3].T @ (p - T[:3, 3])
        if self.kind == 'box':
            return bool(np.all(np.abs(v) <= 0.5 * np.asarray(self.dims)))
        if self.kind == 'sphere':
            return bool(v @ v <= self.dims[0] ** 2)
        height, radius = self.dims
        return bool(abs(v[2]) <= 0.5 * height and v[0] ** 2 + v[1] ** 2 <= radius ** 2)


@dataclass(frozen=True)
class PositionConstraint:
    """Frame ``link``'s point ``offset`` (3,) in one of ``regions``; ``name`` names it."""

    name: str
    link: 'Frame'
    offset: np.ndarray
    regions: Tuple[Region, ...]
    frame: Optional['Frame'] = None

    def satisfied(self, T_all):
        """Return whether the configuration of frames ``T_all`` meets it."""
        T_frame, T_link = _pose(T_all, self.frame), _pose(T_all, self.link)
        p_base = T_link[:3, :3] @ self.offset + T_link[:3, 3]
        p = T_frame[:3, :3].T @ (p_base - T_frame[:3, 3])
        return any(r.contains(p) for r in self.regions)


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
        """Return the (x, y, z) errors MoveIt compares with the tolerances."""
        R_desired = _pose(T_all, self.frame)[:3, :3] @ self.R
        diff = R_desired.T @ _pose(T_all, self.link)[:3, :3]
        if self.rotation_vector:
            return np.abs(_rotation_vector(diff))
        xyz, regular = _xyz_euler(diff)
        if not regular and _abs_angle(xyz[0]) > self.tolerances[2] + EPS:
            xyz = np.array([0.0, xyz[1], xyz[0]])         # taken as a pure yaw
        return np.array([_abs_angle(a) for a in xyz])

    def satisfied(self, T_all):
        """Return whether the configuration of frames ``T_all`` meets it."""
        return bool(np.all(self.errors(T_all) < np.asarray(self.tolerances) + EPS))


#: A frame of a configuration: an index into its frames, or a function of them.
Frame = Union[int, Callable[[np.ndarray], np.ndarray]]


def _pose(T_all, frame):
    """Return frame ``frame`` (index, function or None: the base) of the frames T_all."""
    if frame is None:
        return np.eye(4)
    return T_all[frame] if isinstance(frame, (int, np.integer)) else frame(T_all)


def _abs_angle(a):
    """Return |a| wrapped into [0, pi] (MoveIt's normalizeAbsoluteAngle)."""
    r = math.fmod(abs(a), 2 * math.pi)
    return min(2 * math.pi - r, r)


def _xyz_euler(R):
    """Return (intrinsic x-y-z angles, not singular) of R, as MoveIt's calcEulerAngles."""
    rsum = math.sqrt((R[0, 0] ** 2 + R[0, 1] ** 2 + R[1, 2] ** 2 + R[2, 2] ** 2) / 2)
    beta = math.atan2(R[0, 2], rsum)
    if rsum > 4 * EPS:
        return np.array([math.atan2(-R[1, 2], R[2, 2]), beta, math.atan2(-R[0, 1], R[0, 0])]), \
            True
    if R[0, 2] > 0:
        return np.array([math.atan2(R[1, 0] + R[2, 1], R[1, 1] - R[2, 0]), beta, 0.0]), False
    return np.array([math.atan2(R[2, 1] - R[1, 0], R[1, 1] + R[2, 0]), beta, 0.0]), False


def _rotation_vector(R):
    from ..transforms.axis_angle import rotation_vector_from_matrix
    return rotation_vector_from_matrix(R, check=False)


def first_satisfying(robot: Robot, solutions: Sequence[np.ndarray], within: Sequence[bool],
                     constraints: Sequence) -> Tuple[Optional[int], str]:
    """Return (index of the first solution within the limits meeting every constraint, '').

    (None, why) when there is none: the constraints no solution meets, or those met only
    apart (each by some solution, never all by one).
    """
    met = {c.name: False for c in constraints}
    candidates = [q for q, ok in zip(solutions, within) if ok]
    if not candidates:
        return None, 'no solution within the joint limits'
    for k, (q, ok) in enumerate(zip(solutions, within)):
        if not ok:
            continue
        T_all = forward_kinematics(robot, q)
        passed = [c.satisfied(T_all) for c in constraints]
        if all(passed):
            return k, ''
        for c, p in zip(constraints, passed):
            met[c.name] |= p
    never = [name for name, m in met.items() if not m]
    if never:
        return None, 'no solution meets ' + ', '.join(never)
    return None, 'no solution meets ' + ' and '.join(met) + ' together'
