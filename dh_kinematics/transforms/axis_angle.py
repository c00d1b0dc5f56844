"""Axis-angle and rotation-vector representations (Spong sec. 2.5.3, eq. 2.46-2.54)."""

from typing import Tuple

import numpy as np
from numpy.typing import ArrayLike

from .rotations import skew
from .validation import (as_array, check_rotation_matrix, flat_batch, ORTHONORMALITY_TOL,
                         raise_first_bad)
from ..kernels import transforms as _k

#: An axis shorter than this cannot be normalized.
AXIS_NORM_MIN = 1e-12


def matrix_from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> np.ndarray:
    """Return R_{k,theta}, the rotation by ``angle`` about ``axis`` (Rodrigues, eq. 2.46).

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Rotation axis k; it is normalized, so any non-zero length works.
    angle : array_like, shape (...)
        theta in radians (broadcast against the axis' batch shape).

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    Raises
    ------
    ValueError
        A zero axis with a non-zero angle (the rotation is undefined), or non-finite input.

    """
    k, kb = flat_batch(axis, 'axis', (3,))
    t, tb = flat_batch(angle, 'angle', ())
    shape = np.broadcast_shapes(kb, tb)
    if kb != shape or tb != shape:
        k = np.ascontiguousarray(np.broadcast_to(k.reshape(kb + (3,)), shape + (3,))
                                 .reshape(-1, 3))
        t = np.ascontiguousarray(np.broadcast_to(t.reshape(tb), shape).reshape(-1))
    R, bad = _k.matrix_from_axis_angle(k, t)
    if bad >= 0:
        as_array(axis, 'axis', (3,))
        as_array(angle, 'angle', ())
        raise ValueError(f'axis: zero-length axis (|k| < {AXIS_NORM_MIN:g}) with a non-zero '
                         'angle: the rotation is undefined')
    return R.reshape(shape + (3, 3))


def axis_angle_from_matrix(R: ArrayLike, check: bool = True) -> Tuple[np.ndarray, np.ndarray]:
    """Return the equivalent axis k and angle theta of R (eq. 2.48, 2.49).

    theta is in [0, pi]. The book's theta = arccos((Tr R - 1) / 2) and k = v / (2 sin theta),
    v = (r32 - r23, r13 - r31, r21 - r12), lose accuracy near 0 and pi; here theta =
    atan2(|v| / 2, (Tr R - 1) / 2), which is the same angle, and for theta > pi/2 the axis comes
    from the symmetric part (R + R^T) / 2 - cos(theta) I = (1 - cos theta) k k^T, its sign from
    v. Conventions where k is not determined: theta = 0 gives k = (0, 0, 1); theta = pi
    exactly (k and -k are the same rotation, eq. 2.50) gives the k whose largest component is
    positive.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    check : bool
        Check that R is in SO(3).

    Returns
    -------
    axis : ndarray, shape (..., 3), unit length
    angle : ndarray, shape (...)

    """
    Rf, batch = flat_batch(R, 'R', (3, 3))
    out, bad = _k.axis_angle_from_matrix(Rf, check, ORTHONORMALITY_TOL)
    if bad >= 0:
        raise_first_bad(check_rotation_matrix, R, 'R', bad)
    out = out.reshape(batch + (4,))
    return out[..., :3], out[..., 3]


def matrix_from_rotation_vector(r: ArrayLike) -> np.ndarray:
    """Return the rotation of the rotation vector r = theta k (eq. 2.54).

    R = I + (sin theta / theta) S(r) + ((1 - cos theta) / theta^2) S(r)^2, eq. 2.46 written
    with r; the coefficients use their Taylor series near theta = 0, so r = 0 gives I exactly.

    Parameters
    ----------
    r : array_like, shape (..., 3)

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    """
    r = as_array(r, 'r', (3,))
    t2 = np.einsum('...i,...i->...', r, r)
    t = np.sqrt(t2)
    small = t < 1e-4
    ts = np.where(small, 1.0, t)
    a = np.where(small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0, np.sin(ts) / ts)
    b = np.where(small, 0.5 - t2 / 24.0 + t2 * t2 / 720.0, (1.0 - np.cos(ts)) / (ts * ts))
    S = skew(r)
    R = a[..., None, None] * S + b[..., None, None] * (S @ S)
    R[..., [0, 1, 2], [0, 1, 2]] += 1.0
    return R


def rotation_vector_from_matrix(R: ArrayLike, check: bool = True) -> np.ndarray:
    """Return r = theta k (eq. 2.54) of R, with |r| = theta in [0, pi].

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    check : bool
        Check that R is in SO(3).

    Returns
    -------
    r : ndarray, shape (..., 3)

    """
    k, theta = axis_angle_from_matrix(R, check=check)
    return k * theta[..., None]
