"""Unit quaternions (Spong ch. 2, problems 2-27 to 2-34).

Order: **(x, y, z, w)** everywhere in this package, the order of ROS messages (REP 103) and of
scipy; the book writes Q = (q0, q1, q2, q3) = (w, x, y, z). A rotation by theta about the unit
axis n is q = (n sin(theta/2), cos(theta/2)) (problem 2-27).

Canonical sign: q and -q are the same rotation; functions that return a quaternion computed
from a matrix give w >= 0 (and, when w = 0, the largest of |x|, |y|, |z| positive).
"""

import numpy as np
from numpy.typing import ArrayLike

from .validation import (as_array, check_rotation_matrix, flat_batch, ORTHONORMALITY_TOL,
                         raise_first_bad, UNIT_NORM_TOL)
from ..kernels import transforms as _k


def check_unit_quaternion(q: ArrayLike, name: str = 'q', tol: float = UNIT_NORM_TOL) -> np.ndarray:
    """Check that q, shape ``(..., 4)`` (x, y, z, w), has unit norm within ``tol``.

    Raises
    ------
    ValueError
        Wrong shape, non-finite entries, a zero quaternion, or a norm other than 1.

    """
    q = as_array(q, name, (4,))
    n = np.linalg.norm(q, axis=-1)
    bad = np.abs(n - 1.0) > tol
    if bad.any():
        i = np.unravel_index(np.argmax(np.abs(n - 1.0)), n.shape)
        where = f' at batch index {tuple(int(j) for j in i)}' if n.ndim else ''
        what = 'zero quaternion' if n[i] == 0.0 else f'norm {n[i]:.9g}'
        raise ValueError(f'{name}: not a unit quaternion{where} ({what}; |q| must be 1 '
                         f'within {tol:g}; normalize with quaternion_normalize)')
    return q


def quaternion_normalize(q: ArrayLike) -> np.ndarray:
    """Return q / |q|; shape ``(..., 4)``. Raises ValueError for a (near) zero quaternion."""
    q = as_array(q, 'q', (4,))
    n = np.linalg.norm(q, axis=-1)
    if (n < 1e-12).any():
        raise ValueError('q: zero quaternion cannot be normalized')
    return q / n[..., None]


def quaternion_canonical(q: ArrayLike) -> np.ndarray:
    """Return the sign of q with w >= 0 (w = 0: largest |x|, |y|, |z| positive); ``(..., 4)``."""
    q = as_array(q, 'q', (4,))
    big = np.take_along_axis(q[..., :3], np.argmax(np.abs(q[..., :3]), axis=-1)[..., None],
                             axis=-1)[..., 0]
    neg = (q[..., 3] < 0.0) | ((q[..., 3] == 0.0) & (big < 0.0))
    return np.where(neg[..., None], -q, q)


def matrix_from_quaternion(q: ArrayLike, check: bool = True) -> np.ndarray:
    """Return the rotation matrix of the unit quaternion q = (x, y, z, w) (problem 2-28).

    R = (w^2 - |u|^2) I + 2 u u^T + 2 w S(u) with u = (x, y, z): eq. 2.46 with
    k sin(theta/2) = u and cos(theta/2) = w.

    Parameters
    ----------
    q : array_like, shape (..., 4)
    check : bool
        Check that |q| = 1 (raises ValueError otherwise).

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    """
    qf, batch = flat_batch(q, 'q', (4,))
    R, bad = _k.matrix_from_quaternion(qf, check, UNIT_NORM_TOL)
    if bad >= 0:
        raise_first_bad(check_unit_quaternion, q, 'q', bad)
    return R.reshape(batch + (3, 3))


def quaternion_from_matrix(R: ArrayLike, check: bool = True) -> np.ndarray:
    """Return the unit quaternion (x, y, z, w) of R, canonical sign (problem 2-29).

    Shepperd's method: of 4w^2 = 1 + Tr R, 4x^2 = 1 + 2 r11 - Tr R, ... the largest is taken
    with a square root and the other three components follow from sums and differences of
    off-diagonal entries divided by it, so no square root of a small number is ever taken.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    check : bool
        Check that R is in SO(3).

    Returns
    -------
    q : ndarray, shape (..., 4)

    """
    Rf, batch = flat_batch(R, 'R', (3, 3))
    q, bad = _k.quaternion_from_matrix(Rf, check, ORTHONORMALITY_TOL)
    if bad >= 0:
        raise_first_bad(check_rotation_matrix, R, 'R', bad)
    return q.reshape(batch + (4,))


def quaternion_conjugate(q: ArrayLike) -> np.ndarray:
    """Return Q* = (-x, -y, -z, w), the inverse of a unit quaternion (problem 2-32)."""
    q = as_array(q, 'q', (4,))
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def quaternion_multiply(q1: ArrayLike, q2: ArrayLike) -> np.ndarray:
    """Return the product Z = X Y of quaternions in (x, y, z, w) order (problem 2-30).

    z0 = x0 y0 - x . y and z = x0 y + y0 x + x cross y, with scalar parts x0, y0. The product
    of unit quaternions is the rotation R(q1) R(q2).

    Parameters
    ----------
    q1, q2 : array_like, shape (..., 4)
        Broadcast against each other.

    Returns
    -------
    q : ndarray, shape (..., 4)

    """
    a = as_array(q1, 'q1', (4,))
    b = as_array(q2, 'q2', (4,))
    av, aw = a[..., :3], a[..., 3:]
    bv, bw = b[..., :3], b[..., 3:]
    vec = aw * bv + bw * av + np.cross(av, bv)
    w = aw * bw - np.einsum('...i,...i->...', av, bv)[..., None]
    return np.concatenate([vec, w], axis=-1)


def quaternion_rotate_vector(q: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Rotate v by the unit quaternion q: the vector part of Q (0, v) Q* (problem 2-33).

    Parameters
    ----------
    q : array_like, shape (..., 4)
    v : array_like, shape (..., 3)

    Returns
    -------
    v_rotated : ndarray, shape (..., 3)

    """
    q = check_unit_quaternion(q)
    v = as_array(v, 'v', (3,))
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quaternion_slerp(q0: ArrayLike, q1: ArrayLike, t: ArrayLike) -> np.ndarray:
    """Spherical linear interpolation from q0 (t = 0) to q1 (t = 1) along the shorter arc.

    q(t) = sin((1 - t) W) / sin W q0 + sin(t W) / sin W q1 with cos W = q0 . q1 (q1 negated
    first when q0 . q1 < 0); linear interpolation, renormalized, when W is tiny.

    Parameters
    ----------
    q0, q1 : array_like, shape (..., 4)
        Unit quaternions.
    t : array_like, shape (...)
        Interpolation parameter, usually in [0, 1].

    Returns
    -------
    q : ndarray, shape (..., 4), unit norm

    """
    q0 = check_unit_quaternion(q0, 'q0')
    q1 = check_unit_quaternion(q1, 'q1')
    t = as_array(t, 't', ())
    q0, q1, t = np.broadcast_arrays(q0, q1, t[..., None])
    batch = q0.shape[:-1]
    flat = [np.ascontiguousarray(x).reshape(-1, 4) for x in (q0, q1)]
    return _k.quaternion_slerp(*flat, np.ascontiguousarray(t[..., 0]).reshape(-1)) \
        .reshape(batch + (4,))
