"""Compiled (numba) hot loops: the DH matrix A_i, the FK product and the geometric Jacobian.

Each formula exists once, here; :mod:`dh_kinematics.kinematics` is the checked, documented
interface to it. Kernels take plain float arrays: ``params`` is the model's ``(n, 6)`` table
of rows (a, cos alpha, sin alpha, d, theta offset, prismatic flag), and ``packed`` the
model's :attr:`~dh_kinematics.robot.Robot.kernel_pack`, whose layout is named below
(:func:`pack`, :func:`_unpack`, :func:`is_prismatic_at`, :func:`has_tool_at`,
:func:`n_frames`); nothing else reads its offsets.
"""

import math

import numba
import numpy as np

from .transforms._kernels import _quaternion_from_matrix

_JIT = dict(cache=True, nogil=True, fastmath=False, error_model='numpy')


@numba.njit(**_JIT)
def dh_matrix(q, row, modified, A):
    """Write the link transform A_i(q_i) into the 4 x 4 array A.

    Standard (Spong eq. 3.10): A_i = Rot_{z,theta} Trans_{z,d} Trans_{x,a} Rot_{x,alpha}.
    Modified (Craig): A_i = Rot_{x,alpha} Trans_{x,a} Rot_{z,theta} Trans_{z,d}, with the row's
    a and alpha being a_{i-1} and alpha_{i-1} (the product of Example 2.10).
    """
    a, ca, sa, d, theta = row[0], row[1], row[2], row[3], row[4]
    if row[PRISMATIC_COLUMN] != 0.0:
        d = d + q
    else:
        theta = theta + q
    ct, st = math.cos(theta), math.sin(theta)
    if modified:
        A[0, 0], A[0, 1], A[0, 2], A[0, 3] = ct, -st, 0.0, a
        A[1, 0], A[1, 1], A[1, 2], A[1, 3] = st * ca, ct * ca, -sa, -sa * d
        A[2, 0], A[2, 1], A[2, 2], A[2, 3] = st * sa, ct * sa, ca, ca * d
    else:
        A[0, 0], A[0, 1], A[0, 2], A[0, 3] = ct, -st * ca, st * sa, a * ct
        A[1, 0], A[1, 1], A[1, 2], A[1, 3] = st, ct * ca, -ct * sa, a * st
        A[2, 0], A[2, 1], A[2, 2], A[2, 3] = 0.0, sa, ca, d
    A[3, 0], A[3, 1], A[3, 2], A[3, 3] = 0.0, 0.0, 0.0, 1.0


@numba.njit(**_JIT)
def _affine_product(P, B, out):
    """Write the product P B of homogeneous transforms into out (last rows 0 0 0 1), eq. 2.62."""
    for r in range(3):
        p0, p1, p2 = P[r, 0], P[r, 1], P[r, 2]
        for c in range(4):
            out[r, c] = p0 * B[0, c] + p1 * B[1, c] + p2 * B[2, c]
        out[r, 3] += P[r, 3]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@numba.njit(**_JIT)
def first_bad(q):
    """Index of the first non-finite entry of the flat array q, or -1."""
    for i in range(q.size):
        if not math.isfinite(q.flat[i]):
            return i
    return -1


@numba.njit(**_JIT)
def link_transforms(q, params, modified):
    """A_1 .. A_n for each row of q (N, n): returns (N, n, 4, 4) (eq. 3.2)."""
    N, n = q.shape
    out = np.empty((N, n, 4, 4))
    for k in range(N):
        for i in range(n):
            dh_matrix(q[k, i], params[i], modified, out[k, i])
    return out


@numba.njit(**_JIT)
def _fk_into(qk, params, modified, T_tool, has_tool, A, out):
    """Fill out (n + 1 [+ 1], 4, 4) with T_0^0 = I, T_1^0 .. T_n^0 (eq. 3.3, 3.5), tool."""
    n = qk.shape[0]
    for r in range(4):
        for c in range(4):
            out[0, r, c] = 1.0 if r == c else 0.0
    for i in range(n):
        dh_matrix(qk[i], params[i], modified, A)
        _affine_product(out[i], A, out[i + 1])
    if has_tool:
        _affine_product(out[n], T_tool, out[n + 1])


#: Layout of ``kernel_pack``: n rows of ROW_SIZE DH values (column PRISMATIC_COLUMN is the
#: prismatic flag), the 4 x 4 tool transform, then the flags modified and has_tool.
ROW_SIZE = 6
PRISMATIC_COLUMN = 5
_TOOL_SIZE = 16


def pack(params, modified, T_tool, has_tool):
    """Pack a model's kernel arguments into one flat array (one argument = cheaper calls).

    Layout: the (n, ROW_SIZE) DH rows, the 4 x 4 tool transform, then the flags modified,
    has_tool.
    """
    return np.concatenate([params.ravel(), T_tool.ravel(),
                           [1.0 if modified else 0.0, 1.0 if has_tool else 0.0]])


@numba.njit(**_JIT)
def n_frames(n, has_tool):
    """Return how many frames FK gives: T_0^0 .. T_n^0, plus the tool frame if there is one."""
    return n + 1 + (1 if has_tool else 0)


@numba.njit(**_JIT)
def is_prismatic_at(packed, i):
    """Whether joint i (0-based) of a packed model is prismatic."""
    return packed[ROW_SIZE * i + PRISMATIC_COLUMN] != 0.0


@numba.njit(**_JIT)
def has_tool_at(packed, n):
    """Whether a packed model of n joints has a tool transform."""
    return packed[ROW_SIZE * n + _TOOL_SIZE + 1] != 0.0


@numba.njit(**_JIT)
def _unpack(n, packed):
    """Return (params (n, 6), modified, T_tool (4, 4), has_tool) views of a packed model."""
    rows = ROW_SIZE * n
    params = packed[:rows].reshape((n, ROW_SIZE))
    T_tool = packed[rows:rows + _TOOL_SIZE].reshape((4, 4))
    return params, packed[rows + _TOOL_SIZE] != 0.0, T_tool, has_tool_at(packed, n)


@numba.njit(**_JIT)
def fk_single(q, packed):
    """All frames of one configuration q (n,): returns ((m, 4, 4), index of a bad q or -1)."""
    params, modified, T_tool, has_tool = _unpack(q.shape[0], packed)
    bad = first_bad(q)
    out = np.empty((n_frames(q.shape[0], has_tool), 4, 4))
    if bad < 0:
        A = np.empty((4, 4))
        _fk_into(q, params, modified, T_tool, has_tool, A, out)
    return out, bad


# Below this many configurations a batch runs on one thread: waking the worker threads costs
# more than they save (crossover measured on 2 cores).
PARALLEL_MIN_BATCH = 64
_CHUNKS = 64


@numba.njit(**_JIT)
def _fk_rows(q, params, modified, T_tool, has_tool, out, lo, hi):
    A = np.empty((4, 4))
    for k in range(lo, hi):
        _fk_into(q[k], params, modified, T_tool, has_tool, A, out[k])


@numba.njit(parallel=True, **_JIT)
def fk_batch(q, packed):
    """All frames for each row of q (N, n): ((N, m, 4, 4), flat index of a bad q or -1)."""
    N, n = q.shape
    params, modified, T_tool, has_tool = _unpack(n, packed)
    bad = first_bad(q)
    out = np.empty((N, n_frames(n, has_tool), 4, 4))
    if bad >= 0:
        return out, bad
    if N < PARALLEL_MIN_BATCH:
        _fk_rows(q, params, modified, T_tool, has_tool, out, 0, N)
    else:
        step = (N + _CHUNKS - 1) // _CHUNKS
        for c in numba.prange(_CHUNKS):
            _fk_rows(q, params, modified, T_tool, has_tool, out, c * step,
                     min(N, (c + 1) * step))
    return out, bad


@numba.njit(**_JIT)
def _jacobian_into(frames, params, modified, J):
    """Geometric Jacobian (6, n) at the origin of the last frame, from all frames.

    Column i: (z x (o_e - o), z) for a revolute joint and (z, 0) for a prismatic one, where z
    and o are the joint's axis and a point on it: z_{i-1}, o_{i-1} of frame i - 1 under the
    standard convention (Spong sec. 4.6), z_i, o_i of frame i under the modified one.
    """
    n = params.shape[0]
    e = frames.shape[0] - 1
    ox, oy, oz = frames[e, 0, 3], frames[e, 1, 3], frames[e, 2, 3]
    for i in range(n):
        f = i + 1 if modified else i
        zx, zy, zz = frames[f, 0, 2], frames[f, 1, 2], frames[f, 2, 2]
        if params[i, PRISMATIC_COLUMN] != 0.0:
            J[0, i], J[1, i], J[2, i] = zx, zy, zz
            J[3, i], J[4, i], J[5, i] = 0.0, 0.0, 0.0
        else:
            rx, ry, rz = ox - frames[f, 0, 3], oy - frames[f, 1, 3], oz - frames[f, 2, 3]
            J[0, i] = zy * rz - zz * ry
            J[1, i] = zz * rx - zx * rz
            J[2, i] = zx * ry - zy * rx
            J[3, i], J[4, i], J[5, i] = zx, zy, zz


@numba.njit(**_JIT)
def _jacobian_of(qk, params, modified, T_tool, has_tool, in_tool_frame, frames, A, tmp, J):
    _fk_into(qk, params, modified, T_tool, has_tool, A, frames)
    if not in_tool_frame:
        _jacobian_into(frames, params, modified, J)
        return
    _jacobian_into(frames, params, modified, tmp)
    e = frames.shape[0] - 1
    n = params.shape[0]
    # [R^T 0; 0 R^T] J: both halves expressed in the end frame
    for h in range(2):
        for r in range(3):
            for c in range(n):
                J[3 * h + r, c] = (frames[e, 0, r] * tmp[3 * h, c]
                                   + frames[e, 1, r] * tmp[3 * h + 1, c]
                                   + frames[e, 2, r] * tmp[3 * h + 2, c])


@numba.njit(**_JIT)
def jacobian_single(q, packed, in_tool_frame):
    """Geometric Jacobian (6, n) of one configuration, and the index of a bad q or -1."""
    n = q.shape[0]
    params, modified, T_tool, has_tool = _unpack(n, packed)
    bad = first_bad(q)
    J = np.empty((6, n))
    if bad < 0:
        frames = np.empty((n_frames(n, has_tool), 4, 4))
        _jacobian_of(q, params, modified, T_tool, has_tool, in_tool_frame, frames,
                     np.empty((4, 4)), np.empty((6, n)), J)
    return J, bad


@numba.njit(**_JIT)
def _jacobian_rows(q, params, modified, T_tool, has_tool, in_tool_frame, out, lo, hi):
    n = q.shape[1]
    frames = np.empty((n_frames(n, has_tool), 4, 4))
    A, tmp = np.empty((4, 4)), np.empty((6, n))
    for k in range(lo, hi):
        _jacobian_of(q[k], params, modified, T_tool, has_tool, in_tool_frame, frames, A, tmp,
                     out[k])


@numba.njit(parallel=True, **_JIT)
def jacobian_batch(q, packed, in_tool_frame):
    """Geometric Jacobians (N, 6, n) for each row of q, and the flat index of a bad q or -1."""
    N, n = q.shape
    params, modified, T_tool, has_tool = _unpack(n, packed)
    bad = first_bad(q)
    out = np.empty((N, 6, n))
    if bad >= 0:
        return out, bad
    if N < PARALLEL_MIN_BATCH:
        _jacobian_rows(q, params, modified, T_tool, has_tool, in_tool_frame, out, 0, N)
    else:
        step = (N + _CHUNKS - 1) // _CHUNKS
        for c in numba.prange(_CHUNKS):
            _jacobian_rows(q, params, modified, T_tool, has_tool, in_tool_frame, out, c * step,
                           min(N, (c + 1) * step))
    return out, bad


@numba.njit(**_JIT)
def _pose_row(T, quat, out):
    """Write x, y, z, qx, qy, qz, qw (REP 103, w >= 0) of the transform T into out (7,)."""
    out[0], out[1], out[2] = T[0, 3], T[1, 3], T[2, 3]
    _quaternion_from_matrix(T, quat)
    out[3], out[4], out[5], out[6] = quat[0], quat[1], quat[2], quat[3]


@numba.njit(**_JIT)
def stream_values(q, packed, tf_joint, tf_left, tf_right):
    """Values of everything a robot streams for one q (n,): ((k, 7) /tf rows, (m, 7) poses).

    /tf row r is L_r A_j(q_j) R_r with j = tf_joint[r] (A_j of eq. 3.10, L and R constant: the
    identity for a link transform, R = F_j^-1 for a URDF motion link, the URDF link frames of
    an imported robot). Pose rows: T_1^0 .. T_n^0 (and the tool), eq. 3.3. Each row is x, y,
    z, qx, qy, qz, qw. The layout is :class:`dh_kinematics.outputs.OutputLayout`.
    """
    n = q.shape[0]
    params, modified, T_tool, has_tool = _unpack(n, packed)
    k = tf_joint.shape[0]
    tf = np.empty((k, 7))
    A = np.empty((n, 4, 4))
    frames = np.empty((n_frames(n, has_tool), 4, 4))
    poses = np.empty((frames.shape[0] - 1, 7))
    LA, LAR, quat = np.empty((4, 4)), np.empty((4, 4)), np.empty(4)
    for i in range(n):
        dh_matrix(q[i], params[i], modified, A[i])
    for r in range(k):
        _affine_product(tf_left[r], A[tf_joint[r]], LA)
        _affine_product(LA, tf_right[r], LAR)
        _pose_row(LAR, quat, tf[r])
    _fk_into(q, params, modified, T_tool, has_tool, LA, frames)     # the one FK product
    for f in range(1, frames.shape[0]):
        _pose_row(frames[f], quat, poses[f - 1])
    return tf, poses
