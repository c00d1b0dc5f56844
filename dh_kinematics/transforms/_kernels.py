"""Compiled (numba) loops of the hot conversions, with the SO(3) / SE(3) checks fused in.

Every driver takes a flat batch ``(N, ...)`` and returns ``(out, bad)`` where ``bad`` is the
index of the first element that failed its check (-1 if none); the Python wrappers then raise
the precise ValueError through :mod:`.validation`. Formulas and their equation numbers are
documented on the public functions that call these.
"""

import math

import numba
import numpy as np

_JIT = dict(cache=True, nogil=True, fastmath=False, error_model='numpy')
PARALLEL_MIN_BATCH = 2048
_CHUNKS = 64


@numba.njit(**_JIT)
def rotation_ok(R, tol):
    """Return True if R (3, 3) is finite, orthonormal within tol and has det > 0."""
    for i in range(3):
        for j in range(3):
            if not math.isfinite(R[i, j]):
                return False
    for i in range(3):
        for j in range(i, 3):
            s = R[0, i] * R[0, j] + R[1, i] * R[1, j] + R[2, i] * R[2, j]
            if abs(s - (1.0 if i == j else 0.0)) > tol:
                return False
    det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
           - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
           + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))
    return det >= 0.0


@numba.njit(**_JIT)
def _finite(x):
    for i in range(x.size):
        if not math.isfinite(x.flat[i]):
            return False
    return True


@numba.njit(**_JIT)
def _quaternion_from_matrix(R, q):
    r11, r22, r33 = R[0, 0], R[1, 1], R[2, 2]
    tr = r11 + r22 + r33
    if tr >= r11 and tr >= r22 and tr >= r33:
        t = 2.0 * math.sqrt(max(1.0 + tr, 0.0))
        x, y, z, w = ((R[2, 1] - R[1, 2]) / t, (R[0, 2] - R[2, 0]) / t,
                      (R[1, 0] - R[0, 1]) / t, 0.25 * t)
    elif r11 >= r22 and r11 >= r33:
        t = 2.0 * math.sqrt(max(1.0 + 2.0 * r11 - tr, 0.0))
        x, y, z, w = (0.25 * t, (R[1, 0] + R[0, 1]) / t, (R[2, 0] + R[0, 2]) / t,
                      (R[2, 1] - R[1, 2]) / t)
    elif r22 >= r33:
        t = 2.0 * math.sqrt(max(1.0 + 2.0 * r22 - tr, 0.0))
        x, y, z, w = ((R[1, 0] + R[0, 1]) / t, 0.25 * t, (R[2, 1] + R[1, 2]) / t,
                      (R[0, 2] - R[2, 0]) / t)
    else:
        t = 2.0 * math.sqrt(max(1.0 + 2.0 * r33 - tr, 0.0))
        x, y, z, w = ((R[2, 0] + R[0, 2]) / t, (R[2, 1] + R[1, 2]) / t, 0.25 * t,
                      (R[1, 0] - R[0, 1]) / t)
    # canonical sign: w >= 0, and for w = 0 the largest of |x|, |y|, |z| positive
    big = x
    if abs(y) > abs(big):
        big = y
    if abs(z) > abs(big):
        big = z
    if w < 0.0 or (w == 0.0 and big < 0.0):
        x, y, z, w = -x, -y, -z, -w
    q[0], q[1], q[2], q[3] = x, y, z, w


@numba.njit(**_JIT)
def _matrix_from_quaternion(q, R):
    x, y, z, w = q[0], q[1], q[2], q[3]
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@numba.njit(**_JIT)
def _axis_angle_from_matrix(R, out):
    vx, vy, vz = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    vn = math.sqrt(vx * vx + vy * vy + vz * vz)
    theta = math.atan2(0.5 * vn, c)
    if c >= 0.0:
        if vn > 0.0:
            kx, ky, kz = vx / vn, vy / vn, vz / vn
        else:
            kx, ky, kz = 0.0, 0.0, 1.0
    else:
        # symmetric part (R + R^T)/2 - c I = (1 - c) k k^T: the column of the largest diagonal
        d0, d1, d2 = R[0, 0] - c, R[1, 1] - c, R[2, 2] - c
        if d0 >= d1 and d0 >= d2:
            kx, ky, kz = d0, 0.5 * (R[1, 0] + R[0, 1]), 0.5 * (R[2, 0] + R[0, 2])
        elif d1 >= d2:
            kx, ky, kz = 0.5 * (R[0, 1] + R[1, 0]), d1, 0.5 * (R[2, 1] + R[1, 2])
        else:
            kx, ky, kz = 0.5 * (R[0, 2] + R[2, 0]), 0.5 * (R[1, 2] + R[2, 1]), d2
        n = math.sqrt(kx * kx + ky * ky + kz * kz)
        kx, ky, kz = kx / n, ky / n, kz / n
        if kx * vx + ky * vy + kz * vz < 0.0:
            kx, ky, kz = -kx, -ky, -kz
    out[0], out[1], out[2], out[3] = kx, ky, kz, theta


@numba.njit(**_JIT)
def _matrix_from_axis_angle(k, theta, R):
    n = math.sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2])
    if n < 1e-12:
        kx, ky, kz = 0.0, 0.0, 1.0
    else:
        kx, ky, kz = k[0] / n, k[1] / n, k[2] / n
    c, s = math.cos(theta), math.sin(theta)
    v = 1.0 - c
    R[0, 0] = kx * kx * v + c
    R[0, 1] = kx * ky * v - kz * s
    R[0, 2] = kx * kz * v + ky * s
    R[1, 0] = kx * ky * v + kz * s
    R[1, 1] = ky * ky * v + c
    R[1, 2] = ky * kz * v - kx * s
    R[2, 0] = kx * kz * v - ky * s
    R[2, 1] = ky * kz * v + kx * s
    R[2, 2] = kz * kz * v + c


@numba.njit(**_JIT)
def _euler_zyz_from_matrix(R, singular_tol, out):
    r13, r23 = R[0, 2], R[1, 2]
    phi = 0.0 if math.hypot(r13, r23) < singular_tol else math.atan2(r23, r13)
    cf, sf = math.cos(phi), math.sin(phi)
    out[0] = phi
    out[1] = math.atan2(abs(cf * r13 + sf * r23), R[2, 2])
    out[2] = math.atan2(cf * R[1, 0] - sf * R[0, 0], cf * R[1, 1] - sf * R[0, 1])


@numba.njit(**_JIT)
def _matrix_from_euler_zyz(a, R):
    cf, sf = math.cos(a[0]), math.sin(a[0])
    ct, st = math.cos(a[1]), math.sin(a[1])
    cp, sp = math.cos(a[2]), math.sin(a[2])
    R[0, 0] = cf * ct * cp - sf * sp
    R[0, 1] = -cf * ct * sp - sf * cp
    R[0, 2] = cf * st
    R[1, 0] = sf * ct * cp + cf * sp
    R[1, 1] = -sf * ct * sp + cf * cp
    R[1, 2] = sf * st
    R[2, 0] = -st * cp
    R[2, 1] = st * sp
    R[2, 2] = ct


@numba.njit(**_JIT)
def _invert_transform(T, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = T[j, i]
        out[i, 3] = -(T[0, i] * T[0, 3] + T[1, i] * T[1, 3] + T[2, i] * T[2, 3])
        out[3, i] = 0.0
    out[3, 3] = 1.0


@numba.njit(**_JIT)
def _transform_ok(T, tol):
    return (_finite(T) and abs(T[3, 0]) <= tol and abs(T[3, 1]) <= tol and abs(T[3, 2]) <= tol
            and abs(T[3, 3] - 1.0) <= tol and rotation_ok(T[:3, :3], tol))


@numba.njit(**_JIT)
def transform_ok(T, tol):
    """Return True if the single 4 x 4 T passes :func:`validation.check_transform`."""
    return _transform_ok(T, tol)


# -- drivers: (N, ...) in, (out, first bad index) back; threads for large batches ---------------
# Each op has one element kernel above; the driver below is the same loop for all of them,
# written out per op because numba cannot cache a loop that takes a kernel as an argument.

@numba.njit(**_JIT)
def _rows_quaternion_from_matrix(R, check, tol, out, lo, hi):
    for k in range(lo, hi):
        if check and not rotation_ok(R[k], tol):
            return k
        _quaternion_from_matrix(R[k], out[k])
    return -1


@numba.njit(parallel=True, **_JIT)
def quaternion_from_matrix(R, check, tol):
    """(N, 3, 3) -> (N, 4) x, y, z, w."""
    N = R.shape[0]
    out = np.empty((N, 4))
    if N < PARALLEL_MIN_BATCH:
        return out, _rows_quaternion_from_matrix(R, check, tol, out, 0, N)
    bad = np.full(_CHUNKS, -1)
    step = (N + _CHUNKS - 1) // _CHUNKS
    for c in numba.prange(_CHUNKS):
        bad[c] = _rows_quaternion_from_matrix(R, check, tol, out, c * step,
                                              min(N, (c + 1) * step))
    return out, _first(bad)


@numba.njit(**_JIT)
def _first(bad):
    for b in bad:
        if b >= 0:
            return b
    return -1


@numba.njit(**_JIT)
def _rows_matrix_from_quaternion(q, check, tol, out, lo, hi):
    for k in range(lo, hi):
        if check:
            if not _finite(q[k]):
                return k
            n = math.sqrt(q[k, 0] ** 2 + q[k, 1] ** 2 + q[k, 2] ** 2 + q[k, 3] ** 2)
            if abs(n - 1.0) > tol:
                return k
        _matrix_from_quaternion(q[k], out[k])
    return -1


@numba.njit(parallel=True, **_JIT)
def matrix_from_quaternion(q, check, tol):
    """(N, 4) -> (N, 3, 3)."""
    N = q.shape[0]
    out = np.empty((N, 3, 3))
    if N < PARALLEL_MIN_BATCH:
        return out, _rows_matrix_from_quaternion(q, check, tol, out, 0, N)
    bad = np.full(_CHUNKS, -1)
    step = (N + _CHUNKS - 1) // _CHUNKS
    for c in numba.prange(_CHUNKS):
        bad[c] = _rows_matrix_from_quaternion(q, check, tol, out, c * step,
                                              min(N, (c + 1) * step))
    return out, _first(bad)


@numba.njit(**_JIT)
def _rows_axis_angle_from_matrix(R, check, tol, out, lo, hi):
    for k in range(lo, hi):
        if check and not rotation_ok(R[k], tol):
            return k
        _axis_angle_from_matrix(R[k], out[k])
    return -1


@numba.njit(parallel=True, **_JIT)
def axis_angle_from_matrix(R, check, tol):
    """(N, 3, 3) -> (N, 4): kx, ky, kz, theta."""
    N = R.shape[0]
    out = np.empty((N, 4))
    if N < PARALLEL_MIN_BATCH:
        return out, _rows_axis_angle_from_matrix(R, check, tol, out, 0, N)
    bad = np.full(_CHUNKS, -1)
    step = (N + _CHUNKS - 1) // _CHUNKS
    for c in numba.prange(_CHUNKS):
        bad[c] = _rows_axis_angle_from_matrix(R, check, tol, out, c * step,
                                              min(N, (c + 1) * step))
    return out, _first(bad)


@numba.njit(**_JIT)
def _rows_matrix_from_axis_angle(k, theta, out, lo, hi):
    for i in range(lo, hi):
        if not (_finite(k[i]) and math.isfinite(theta[i])):
            return i
        if theta[i] != 0.0 and k[i, 0] ** 2 + k[i, 1] ** 2 + k[i, 2] ** 2 < 1e-24:
            return i
        _matrix_from_axis_angle(k[i], theta[i], out[i])
    return -1


@numba.njit(parallel=True, **_JIT)
def matrix_from_axis_angle(k, theta):
    """(N, 3), (N,) -> (N, 3, 3)."""
    N = k.shape[0]
    out = np.empty((N, 3, 3))
    if N < PARALLEL_MIN_BATCH:
        return out, _rows_matrix_from_axis_angle(k, theta, out, 0, N)
    bad = np.full(_CHUNKS, -1)
    step = (N + _CHUNKS - 1) // _CHUNKS
    for c in numba.prange(_CHUNKS):
        bad[c] = _rows_matrix_from_axis_angle(k, theta, out, c * step, min(N, (c + 1) * step))
    return out, _first(bad)


@numba.njit(**_JIT)
def _rows_euler_zyz_from_matrix(R, check, tol, singular_tol, out, lo, hi):
    for k in range(lo, hi):
        if check and not rotation_ok(R[k], tol):
            return k
        _euler_zyz_from_matrix(R[k], singular_tol, out[k])
    return -1


@numba.njit(parallel=True, **_JIT)
def euler_zyz_from_matrix(R, check, tol, singular_tol):
    """(N, 3, 3) -> (N, 3): phi, theta, psi."""
    N = R.shape[0]
    out = np.empty((N, 3))
    if N < PARALLEL_MIN_BATCH:
        return out, _rows_euler_zyz_from_matrix(R, check, tol, singular_tol, out, 0, N)
    bad = np.full(_CHUNKS, -1)
    step = (N + _CHUNKS - 1) // _CHUNKS
    for c in numba.prange(_CHUNKS):
        bad[c] = _rows_euler_zyz_from_matrix(R, check, tol, singular_tol, out, c * step,
                                             min(N, (c + 1) * step))
    return out, _first(bad)


@numba.njit(**_JIT)
def _rows_matrix_from_euler_zyz(a, out, lo, hi):
    for k in range(lo, hi):
        if not _finite(a[k]):
            return k
        _matrix_from_euler_zyz(a[k], out[k])
    return -1


@numba.njit(parallel=True, **_JIT)
def matrix_from_euler_zyz(a):
    """(N, 3) -> (N, 3, 3)."""
    N = a.shape[0]
    out = np.empty((N, 3, 3))
    if N < PARALLEL_MIN_BATCH:
        return out, _rows_matrix_from_euler_zyz(a, out, 0, N)
    bad = np.full(_CHUNKS, -1)
    step = (N + _CHUNKS - 1) // _CHUNKS
    for c in numba.prange(_CHUNKS):
        bad[c] = _rows_matrix_from_euler_zyz(a, out, c * step, min(N, (c + 1) * step))
    return out, _first(bad)


@numba.njit(**_JIT)
def _rows_invert_transform(T, check, tol, out, lo, hi):
    for k in range(lo, hi):
        if check and not _transform_ok(T[k], tol):
            return k
        _invert_transform(T[k], out[k])
    return -1


@numba.njit(parallel=True, **_JIT)
def invert_transform(T, check, tol):
    """(N, 4, 4) -> (N, 4, 4)."""
    N = T.shape[0]
    out = np.empty((N, 4, 4))
    if N < PARALLEL_MIN_BATCH:
        return out, _rows_invert_transform(T, check, tol, out, 0, N)
    bad = np.full(_CHUNKS, -1)
    step = (N + _CHUNKS - 1) // _CHUNKS
    for c in numba.prange(_CHUNKS):
        bad[c] = _rows_invert_transform(T, check, tol, out, c * step, min(N, (c + 1) * step))
    return out, _first(bad)
