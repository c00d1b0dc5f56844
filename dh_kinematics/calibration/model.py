"""The arm to calibrate in axis form: joint axes at q = 0, and the small errors on each.

The product of exponentials (Spong eq. 3.10's chain, written at q = 0): with joint i's unit
direction h_i through the point r_i (frame 0) and the end frame M at q = 0,

    T_device_marker(q) = T_device_0 exp(xi_1 (q_1 + dq_1)) ... exp(xi_n (q_n + dq_n)) M T_marker

where exp(xi theta) is the rotation R_{h,theta} (Rodrigues, eq. 2.46) about the line (h, r), or
the translation theta h for a prismatic joint. Unlike DH parameters this form stays regular on
parallel and nearly parallel consecutive axes (a UR arm's joints 2-4), where a DH d runs off
to tens of metres.

The parameters x are errors from the nominal arm, each named (:attr:`ErrorModel.names`):

* per joint: its zero offset dq (rad or m), its direction turned by two small angles about
  two unit vectors e1, e2 normal to h, and (revolute joints) its line moved along e1, e2 (m);
* the end frame M: a small rotation vector and a translation, in M's frame;
* the device -> frame 0 transform and the marker on the end frame (position, and with
  orientations its rotation), taken as a whole (initial values from a registration).

Lengths are metres and angles radians, as everywhere inside.
"""

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from ..axes import axes_at_zero
from ..geometry import any_normal
from ..kinematics import end_pose
from ..robot import Robot
from ..transforms.axis_angle import matrix_from_axis_angle, matrix_from_rotation_vector


def apply(R, v):
    """Return R v (..., 3) of matrices R (..., 3, 3) and vectors v (..., 3), broadcast."""
    return (R @ v[..., None])[..., 0]


def transforms_from_params(P):
    """T (..., 4, 4) of parameter rows (rotation vector, translation) (..., 6)."""
    T = np.zeros(P.shape[:-1] + (4, 4))
    T[..., :3, :3] = matrix_from_rotation_vector(P[..., :3])
    T[..., :3, 3] = P[..., 3:6]
    T[..., 3, 3] = 1.0
    return T


def transform_from_params(p):
    """T (4, 4) of (rotation vector (3,), translation (3,)): one row of the batch form."""
    return transforms_from_params(np.asarray(p, dtype=float)[None])[0]


@dataclass(frozen=True)
class Arm:
    """An arm in axis form: directions h (n, 3), points r (n, 3), kinds 'R'/'P', end M."""

    h: np.ndarray
    r: np.ndarray
    kinds: str
    M: np.ndarray

    def forward(self, Q):
        """T_0_end (N, 4, 4) for joint values Q (N, n): the product of exponentials.

        A batch of arms (h, r (P, n, 3), M (P, 4, 4)) takes Q (P, N, n): (P, N, 4, 4).
        """
        R, p = self.frames(Q)
        return self.end_of(R[..., -1, :, :], p[..., -1, :])

    def end_of(self, R, p):
        """T_0_end = P_n M (..., 4, 4) of the last product P_n of :meth:`frames`."""
        M = np.asarray(self.M)
        Mb = M[:, None] if M.ndim == 3 else M
        T = np.zeros(R.shape[:-2] + (4, 4))
        T[..., :3, :3] = R @ Mb[..., :3, :3]
        T[..., :3, 3] = apply(R, Mb[..., :3, 3]) + p
        T[..., 3, 3] = 1.0
        return T

    def frames(self, Q):
        """Return the partial products P_i = exp(xi_1 q_1) ... exp(xi_i q_i), i = 0..n.

        As rotations (..., n + 1, 3, 3) and translations (..., n + 1, 3), P_0 the identity
        (the batch shapes of :meth:`forward`).
        """
        Q = np.asarray(Q, dtype=float)
        Q = Q[None] if Q.ndim == 1 else Q
        shape = Q.shape[:-1]
        R = np.broadcast_to(np.eye(3), shape + (3, 3)).copy()
        p = np.zeros(shape + (3,))
        Rs, ps = [R], [p]
        h, r = np.asarray(self.h), np.asarray(self.r)
        if h.ndim == 3:                                # one row of arms per batch of Q
            h, r = h[:, None], r[:, None]
        h = np.broadcast_to(h, shape + h.shape[-2:])
        r = np.broadcast_to(r, shape + r.shape[-2:])
        revolute = np.array([k == 'R' for k in self.kinds])
        # every joint's exp(xi_i q_i) at once: a rotation about (h_i, r_i), or q_i h_i
        Rj = np.where(revolute[:, None, None], matrix_from_axis_angle(h, Q), np.eye(3))
        tj = np.where(revolute[:, None], r - apply(Rj, r),
                      Q[..., None] * h)
        for i in range(len(self.kinds)):
            p = p + apply(R, tj[..., i, :])
            R = R @ Rj[..., i, :, :]
            Rs.append(R)
            ps.append(p)
        return np.stack(Rs, axis=-3), np.stack(ps, axis=-2)


def nominal_arm(robot: Robot) -> Arm:
    """Return the robot's :class:`Arm` in frame 0 (its axes and end frame at q = 0)."""
    ax = axes_at_zero(robot)
    return Arm(np.array(ax.h), np.array(ax.r), ax.kinds, end_pose(robot, np.zeros(robot.n)))


class ErrorModel:
    """The error parameters of a nominal arm, the device frame and the marker.

    ``pose``: measurements carry the marker's orientation (its rotation is a parameter).
    """

    def __init__(self, arm: Arm, joint_names: Tuple[str, ...], pose: bool):
        self.arm, self.pose, self.n = arm, pose, len(arm.kinds)
        self.e1 = np.array([any_normal(h) for h in arm.h])
        self.e2 = np.cross(arm.h, self.e1)
        names = []
        for name, kind in zip(joint_names, arm.kinds):
            names += [f'{name}.zero_offset', f'{name}.axis_tilt_1', f'{name}.axis_tilt_2']
            if kind == 'R':
                names += [f'{name}.axis_shift_1', f'{name}.axis_shift_2']
        names += [f'end.{c}' for c in ('rx', 'ry', 'rz', 'x', 'y', 'z')]
        names += [f'device.{c}' for c in ('rx', 'ry', 'rz', 'x', 'y', 'z')]
        names += [f'marker.{c}' for c in (('rx', 'ry', 'rz') if pose else ()) + ('x', 'y', 'z')]
        self.names = tuple(names)
        self.size = len(names)

    def arm_of(self, x) -> Tuple[Arm, np.ndarray]:
        """Return (the arm with the errors x, the zero offsets (n,)): :meth:`arms_of`'s row."""
        h, r, M, dq = self.arms_of(np.asarray(x, dtype=float)[None])
        return Arm(h[0], r[0], self.arm.kinds, M[0]), dq[0]

    def columns(self):
        """Return the index arrays of x's parts.

        (zero offsets (n,), tilts (n, 2), shifts (n, 2) with -1 where a prismatic joint has
        none, end (6,), device (6,), marker).
        """
        if not hasattr(self, '_columns'):
            k, dq, tilt, shift = 0, [], [], []
            for kind in self.arm.kinds:
                dq.append(k)
                tilt.append([k + 1, k + 2])
                shift.append([k + 3, k + 4] if kind == 'R' else [-1, -1])
                k += 5 if kind == 'R' else 3
            self._columns = (np.array(dq), np.array(tilt), np.array(shift),
                             np.arange(k, k + 6), np.arange(k + 6, k + 12),
                             np.arange(k + 12, self.size))
        return self._columns

    def arms_of(self, X):
        """Return (h (P, n, 3), r (P, n, 3), M (P, 4, 4), dq (P, n)) of error rows X.

        :meth:`arm_of` for every row of X (P, size) at once.
        """
        dq, tilt, shift, end, _, _ = self.columns()
        T = X[:, tilt]                                           # (P, n, 2)
        W = T[..., 0, None] * self.e1 + T[..., 1, None] * self.e2
        h = apply(matrix_from_rotation_vector(W), self.arm.h)
        S = np.where(shift[None] >= 0, X[:, np.maximum(shift, 0)], 0.0)
        r = self.arm.r + S[..., 0, None] * self.e1 + S[..., 1, None] * self.e2
        M = self.arm.M @ transforms_from_params(X[:, end])
        return h, r, M, X[:, dq]

    def markers_of(self, X):
        """T_end_marker (P, 4, 4) of error rows X (P, size) (before the marker's reference)."""
        mk = self.columns()[5]
        if self.pose:
            return transforms_from_params(X[:, mk])
        T = np.broadcast_to(np.eye(4), (len(X), 4, 4)).copy()
        T[:, :3, 3] = X[:, mk]
        return T

    def marker_of(self, x):
        """T_end_marker (4, 4) of the errors x: :meth:`markers_of`'s row."""
        return self.markers_of(np.asarray(x, dtype=float)[None])[0]

    def device_of(self, x):
        """Return the device -> frame 0 error transform (4, 4) of x (after the registration's)."""
        return transform_from_params(np.asarray(x, dtype=float)[self.columns()[4]])
