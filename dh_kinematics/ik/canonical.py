"""A 6R arm's standard DH table read from its axes: the DH-table closed forms for any convention.

The DH-table families of :mod:`.families` (``ur``, ``spherical_wrist``) read a standard table
with their own sign pattern (alpha_2 = 0, alpha_5 = -alpha_4, ...). The same arm written in
Craig's convention, with other alpha signs, or imported from a URDF has another table and
would go to the slower geometric kernels. Here the table is rebuilt from where the axes are at
q = 0 (Spong sec. 3.2's construction, eq. 3.10): frame 0 is the base where its z lies along
axis 1 through its origin, else a fixed frame on axis 1 (``T_base``); z_i along axis i + 1;
x_i along the common normal of z_{i-1} and z_i; with the sign choices that give the
families' pattern (z_i along z_{i-1} where the axes are parallel, x_5 giving alpha_5 =
-alpha_4). A joint whose z_{i-1} points against its axis turns the other way: its DH
variable is -q_i (``signs``). Frame 6 keeps z_5 and x_5; the rest of the end frame is the
tool.

The chain read from the end can be rebuilt the same way (``reversed``): with M the end frame
at q = 0, M T_0_end^-1 = g_6(-q_6) ... g_1(-q_1) is a chain on axes 6..1 whose end frame at
q = 0 is the identity. An arm whose first three axes meet (the ``base_wrist`` families) is
then a wrist-at-the-end arm, solved by the same kernels on T_0_end^-1, its joint i being
-q_{7-i}.

The rebuilt table is kept only if its FK reproduces the robot's end frame (1e-12 m / rad on
random configurations). The kernels solve it and map the joints back (q_i = s_i
(theta_i - theta offset_i)); every answer is still checked with the robot's own FK.

A URDF's rounded angles (10 digits: twists 5e-12 rad off 90 deg) leave no table of the
families' exact pattern. With ``snap``, axes within GEOMETRY_TOL (1e-9) of parallel count as
parallel and the rebuilt twists, a_i and d_i within it of a multiple of 90 deg or of 0 take
that value: the family's table of an arm that is within round-off of it (its FK kept within
1e-8 m / rad, ``deviation``). The kernels then solve the rounded table; their answers are
about ``deviation`` from their targets (the Kinova Jaco 2's URDF: 1.4e-11), which the check
with the robot's own FK measures and reports, as for every answer.
"""

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np

from .families import axes_at_zero
from ..geometry import (any_normal, closest_parameters, dh_row, EXACT_TOL, frame,
                        GEOMETRY_TOL, signed_angle, SNAP_DEVIATION, unit)
from ..kernels.chain import ROW_SIZE
from ..kinematics import end_pose
from ..robot import Joint, Robot, RobotModelError
from ..transforms.homogeneous import invert_transform

_HP = math.pi / 2


@dataclass(frozen=True)
class Canonical:
    """The standard DH model of an arm's axes and the direction s_i (+-1) of each joint in it.

    ``T_base``: its frame 0 in the robot's base frame (the identity where the base's z lies
    along axis 1 through its origin): T_0_end = T_base FK(s q). With ``reversed``, the table
    of the chain read from the end: T_0_end^-1 = T_base FK(s q'), q'_i = -q_{n+1-i}.
    """

    robot: Robot
    signs: np.ndarray
    T_base: np.ndarray
    #: the largest difference of its FK from the robot's found (m / rad); 0.0 unless snapped
    deviation: float = 0.0
    reversed: bool = False


def _frame_0(h1, r1, tol):
    """Return (sign of joint 1, frame 0): the base's own axes where they fit axis 1."""
    ez = np.array([0.0, 0.0, 1.0])
    if np.linalg.norm(np.cross(h1, ez)) < tol and \
            np.linalg.norm(r1 - np.dot(r1, ez) * ez) < tol:             # through the origin
        return (1.0 if h1 @ ez > 0 else -1.0), np.eye(4)
    return 1.0, frame(r1 - np.dot(r1, h1) * h1, h1, any_normal(h1))


def _frames(h, r, tol=EXACT_TOL):
    """Return (signs, frames 0..5 (4 x 4)) of the axes h (6, 3), r (6, 3).

    Spong's assignment (:mod:`dh_kinematics.geometry`) with the families' sign choices: z_i
    along z_{i-1} where the axes are parallel (the joint's sign then -1 if it points the other
    way), x_5 giving alpha_5 = -alpha_4.
    """
    signs = np.ones(6)
    signs[0], F0 = _frame_0(h[0], r[0], tol)
    frames = [F0]
    alpha_prev = 0.0
    for i in range(1, 6):
        F = frames[-1]
        xp, zp, op = F[:3, 0], F[:3, 2], F[:3, 3]
        u = h[i]
        c = np.cross(zp, u)
        if np.linalg.norm(c) < tol:                       # parallel: z_i along z_{i-1}
            signs[i] = 1.0 if u @ zp > 0 else -1.0
            u = zp.copy()
            w = r[i] - op
            w = w - np.dot(w, zp) * zp
            if np.linalg.norm(w) < tol:                   # the same line
                x, o = xp.copy(), op.copy()
            else:
                x, o = unit(w), op + w                   # d_i = 0
        else:
            x = unit(c)
            if i == 5 and abs(math.sin(alpha_prev)) > tol:
                x = -math.copysign(1.0, math.sin(alpha_prev)) * x     # alpha_5 = -alpha_4
            # o_i: the point of axis i + 1 on the common normal with z_{i-1} (unit axes:
            # u . u computed moves these tables' last bits and with them
            # base_wrist_slanted's answers at its singular targets)
            t, _ = closest_parameters(r[i], u, op, zp, unit=True)
            o = r[i] + t * u
        alpha_prev = signed_angle(zp, u, x)
        frames.append(frame(o, u, x))
    return signs, frames


def _rounded(x, unit):
    """Return x as the nearest multiple of ``unit`` where it is within GEOMETRY_TOL of it."""
    k = round(x / unit)
    return k * unit if abs(x - k * unit) < GEOMETRY_TOL else x


def canonical_table(robot: Robot, snap: bool = False,
                    reversed: bool = False) -> Optional[Canonical]:
    """Return the standard DH table rebuilt from a 6R arm's axes, or None.

    None for other arms, or where the rebuilt table's FK misses the robot's (then the
    geometric kernels serve it). With ``snap``: the table rounded to the families' pattern;
    with ``reversed``: the table of the chain read from the end (module docstring).
    """
    if robot.n != 6 or robot.is_prismatic.any():
        return None
    ax = axes_at_zero(robot)
    M = end_pose(robot, np.zeros(6))
    if reversed:
        h, r, E = ax.h[::-1], ax.r[::-1], np.eye(4)

        def target(Q):                                     # M T_0_end^-1 at q = -q'[::-1]
            return M @ invert_transform(end_pose(robot, -Q[:, ::-1]), check=False)
    else:
        h, r, E, target = ax.h, ax.r, M, lambda Q: end_pose(robot, Q)
    signs, frames = _frames(h, r, GEOMETRY_TOL if snap else EXACT_TOL)
    rows = [dh_row(F_prev, F) for F_prev, F in zip(frames, frames[1:])]
    if snap:
        rows = [(_rounded(a, 1.0), _rounded(alpha, _HP), _rounded(d, 1.0), theta)
                for a, alpha, d, theta in rows]
    B, F5 = frames[0], frames[-1]
    x5, z5, o5 = F5[:3, 0], F5[:3, 2], F5[:3, 3]
    d6 = float(np.dot(E[:3, 3] - o5, z5))
    rows.append((0.0, 0.0, d6, 0.0))
    F6 = frame(o5 + d6 * z5, z5, x5)
    tool = np.linalg.solve(F6, E)                 # F6 and E in the base frame
    tool[3] = (0.0, 0.0, 0.0, 1.0)
    has_tool = not np.array_equal(tool, np.eye(4))
    joints = tuple(Joint(f'axis{i + 1}', 'revolute', a, alpha, d, theta, -math.pi, math.pi,
                         f'frame{i + 1}') for i, (a, alpha, d, theta) in enumerate(rows))
    try:                          # a table no model accepts is no closed form, not an error
        canon = Robot(robot.name + '_canonical', 'standard', joints,
                      T_n_tool=tool if has_tool else None,
                      tool_frame='tool' if has_tool else None)
    except RobotModelError:
        return None
    rng = np.random.default_rng(0)
    Q = rng.uniform(-math.pi, math.pi, (16, 6))
    deviation = float(np.abs(B @ end_pose(canon, Q * signs) - target(Q)).max())
    if deviation > (SNAP_DEVIATION if snap else EXACT_TOL) * max(1.0, robot.reach):
        return None
    return Canonical(canon, signs, invert_transform(M, check=False) @ B if reversed else B,
                     deviation if snap else 0.0, reversed)


def ik_pack(robot: Robot, canon: Canonical) -> np.ndarray:
    """Return the closed-form kernels' model of ``robot`` solved through ``canon``.

    ``robot.kernel_pack`` (the FK check's model), then the rebuilt table's rows, the
    inverses of its base frame and of its tool, and the joints' signs (``native/chain.hpp``'s
    ``canon_size``).
    """
    c = canon.robot
    tool = np.eye(4) if c.T_n_tool is None else c.T_n_tool
    return np.concatenate([robot.kernel_pack, c.kernel_pack[:ROW_SIZE * robot.n],
                           invert_transform(canon.T_base, check=False).ravel(),
                           invert_transform(tool, check=False).ravel(),
                           canon.signs])
