"""Forward kinematics of every frame, relative transforms and the geometric Jacobian (ch. 3).

All functions take one joint vector ``(n,)`` or a batch ``(..., n)`` (radians for revolute,
metres for prismatic joints). The compiled kernels are C++ in :mod:`dh_kinematics._native`
(``native/chain.hpp``).
"""

from typing import Optional, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike

from .kernels import chain as _chain
from .robot import Robot
from .transforms.homogeneous import invert_transform


def _as_q(robot, q):
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 0 or q.shape[-1] != robot.n:
        raise ValueError(f'q: expected {robot.n} joint values for {robot.name} '
                         f'({", ".join(robot.joint_names)}), got shape {q.shape}')
    return q


def _raise_bad(robot, q, bad):
    j = bad % robot.n
    raise ValueError(f'q: joint {robot.joints[j].name!r} is {q.flat[bad]} (not finite)')


def _checked(robot, q, kernel, *extra):
    """Call a kernel the kernel refused, or that numpy must convert, on q as before.

    The kernels take float64-convertible (..., n) and raise a bare ValueError / TypeError for
    anything else; this path converts q as ``np.asarray(q, float64)`` does and raises the
    precise ValueError (the joint's name, or the expected shape).
    """
    q = _as_q(robot, q)
    bad = _chain.first_bad(q)
    if bad >= 0:
        _raise_bad(robot, q, bad)
    return kernel(q, robot.kernel_pack, *extra)


def warm_up(robot: Robot) -> None:
    """Run every single-configuration kernel once, before the first request.

    The kernels are compiled at install time, so nothing is compiled here; the first calls
    only fault in the extension's pages and fill the CPU caches (microseconds). A node calls
    this at start so that its first request is as fast as the later ones.
    """
    q = robot.q_home
    link_transforms(robot, q)
    forward_kinematics(robot, q)
    jacobian(robot, q)
    jacobian(robot, q, frame='tool')


def link_transforms(robot: Robot, q: ArrayLike) -> np.ndarray:
    """Return the link transforms A_1(q_1) .. A_n(q_n) (eq. 3.2, 3.10).

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (..., n)

    Returns
    -------
    A : ndarray, shape (..., n, 4, 4)
        ``A[..., i - 1]`` is A_i = T_i^{i-1}.

    """
    q = _as_q(robot, q)
    q2 = np.ascontiguousarray(q.reshape(-1, robot.n))
    bad = _chain.first_bad(q2)
    if bad >= 0:
        _raise_bad(robot, q2, bad)
    A = _chain.link_transforms(q2, robot.params, robot.modified)
    return A.reshape(q.shape[:-1] + A.shape[1:])


def fixed_link_factors(robot: Robot) -> np.ndarray:
    """Return F_i = Trans_{x,a_i} Rot_{x,alpha_i}, (n, 4, 4), of a standard-DH robot.

    Eq. 3.10 splits A_i = [Rot_{z,theta_i} Trans_{z,d_i}] F_i: the bracket is the joint's motion
    about z_{i-1}, F_i does not depend on q. The URDF export uses F_i as the fixed joint from
    the link ``<frame_i>_joint`` to frame i, and the node streams that link as A_i F_i^-1.
    Cos and sin of alpha_i are the model's (exact at multiples of pi/2).
    """
    if robot.modified:
        raise ValueError(f'{robot.name}: the F_i split is defined for standard DH only '
                         "(Craig's A_i is a URDF joint as it is)")
    F = np.zeros((robot.n, 4, 4))
    a, ca, sa = robot.params[:, 0], robot.params[:, 1], robot.params[:, 2]
    F[:, 0, 0], F[:, 0, 3] = 1.0, a
    F[:, 1, 1], F[:, 1, 2], F[:, 2, 1], F[:, 2, 2] = ca, -sa, sa, ca
    F[:, 3, 3] = 1.0
    return F


def forward_kinematics(robot: Robot, q: ArrayLike, world: bool = False) -> np.ndarray:
    """Return every frame in the base frame: T_0^0 = I, T_1^0, ..., T_n^0, then the tool.

    T_i^0 = A_1 ... A_i (eq. 3.3, 3.5); the tool frame, when the robot has one, is
    T_n^0 T_tool^n. Frame names are ``robot.frame_names``.

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (..., n)
    world : bool
        Premultiply by the robot's fixed world -> base transform (if it has one).

    Returns
    -------
    T_0_i : ndarray, shape (..., n + 1, 4, 4), or (..., n + 2, 4, 4) with a tool

    """
    try:
        T = _chain.forward_kinematics(q, robot.kernel_pack)   # ~0.1 us of Python around it
    except (TypeError, ValueError):
        T = _checked(robot, q, _chain.forward_kinematics)
    if world and robot.T_world_base is not None:
        T = robot.T_world_base @ T
    return T


def end_pose(robot: Robot, q: ArrayLike) -> np.ndarray:
    """Return the end frame (tool, or frame n without a tool) in the base frame, (..., 4, 4)."""
    T = forward_kinematics(robot, q)
    return T[-1] if T.ndim == 3 else T[..., -1, :, :]


def relative_transform(robot: Robot, q: ArrayLike, i: Union[int, str],
                       j: Union[int, str]) -> np.ndarray:
    """Return T_j^i, the pose of frame j in frame i (eq. 3.3), for frame indices or names.

    ``T_j^i = A_{i+1} ... A_j`` for i < j, ``I`` for i = j and ``(T_i^j)^-1`` for i > j.
    Indices count as in :attr:`Robot.frame_names` (0 = base, n + 1 = tool).

    Returns
    -------
    T_i_j : ndarray, shape (..., 4, 4)

    """
    i = robot.frame_index(i) if isinstance(i, str) else int(i)
    j = robot.frame_index(j) if isinstance(j, str) else int(j)
    m = len(robot.frame_names)
    for name, v in (('i', i), ('j', j)):
        if not 0 <= v < m:
            raise ValueError(f'{name}: frame index {v} out of range 0..{m - 1}')
    if i > j:
        return invert_transform(relative_transform(robot, q, j, i), check=False)
    A = link_transforms(robot, q)
    T = np.broadcast_to(np.eye(4), A.shape[:-3] + (4, 4)).copy()
    for k in range(i, j):
        T = T @ (A[..., k, :, :] if k < robot.n else robot.T_n_tool)
    return T


def jacobian(robot: Robot, q: ArrayLike, frame: str = 'base') -> np.ndarray:
    """Return the geometric Jacobian J(q), shape (..., 6, n), of the end frame's origin.

    Rows 0-2 map joint velocities to the linear velocity of the end frame's origin (tool
    frame, or frame n without a tool), rows 3-5 to the angular velocity (Spong sec. 4.6: columns
    z_{i-1} x (o_n - o_{i-1}), z_{i-1} for revolute and z_{i-1}, 0 for prismatic joints).

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (..., n)
    frame : {'base', 'tool'}
        Coordinates of both velocity halves: the base frame 0, or the end frame itself.

    """
    if frame not in ('base', 'tool'):
        raise ValueError(f"frame: expected 'base' or 'tool', got {frame!r}")
    try:
        return _chain.jacobian(q, robot.kernel_pack, frame == 'tool')
    except (TypeError, ValueError):
        return _checked(robot, q, _chain.jacobian, frame == 'tool')


def _task_jacobian(robot, q, rows):
    J = jacobian(robot, q)
    return J if rows is None else J[..., list(rows), :]


def manipulability(robot: Robot, q: ArrayLike,
                   rows: Optional[Sequence[int]] = None) -> np.ndarray:
    """Return Yoshikawa's manipulability, the product of the singular values of J, (...).

    Equal to sqrt(det(J J^T)) for a square or wide J and to sqrt(det(J^T J)) for a tall one;
    zero exactly at a singular configuration.

    Parameters
    ----------
    rows : sequence of int, optional
        Task-space rows of J to keep (0-2 linear x, y, z, 3-5 angular). For an arm that works in
        a subspace, e.g. ``(0, 1)`` for a planar arm, whose manipulability is then
        a1 a2 |sin theta2|. Default: all six.

    """
    s = np.linalg.svd(_task_jacobian(robot, q, rows), compute_uv=False)
    return np.prod(s, axis=-1)


def is_singular(robot: Robot, q: ArrayLike, tol: float = 1e-6,
                rows: Optional[Sequence[int]] = None) -> np.ndarray:
    """Return True where J(q) (or its task rows, see :func:`manipulability`) loses rank.

    Singular means the smallest singular value is below ``tol``. Shape (...).
    """
    s = np.linalg.svd(_task_jacobian(robot, q, rows), compute_uv=False)
    return s[..., -1] < tol
