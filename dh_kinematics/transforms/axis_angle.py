"""Axis-angle and rotation-vector representations (Spong sec. 2.5.3, eq. 2.46-2.54)."""

import numpy as np

from .rotations import skew
from .validation import as_array, check_rotation_matrix

#: An axis shorter than this cannot be normalized.
AXIS_NORM_MIN = 1e-12


def _rodrigues(k, c, s):
    """R_{k,theta} = c I + s S(k) + (1 - c) k k^T for unit k (eq. 2.46); c, s shape (...)."""
    v = 1.0 - c
    kx, ky, kz = k[..., 0], k[..., 1], k[..., 2]
    R = np.empty(k.shape[:-1] + (3, 3))
    R[..., 0, 0] = kx * kx * v + c
    R[..., 0, 1] = kx * ky * v - kz * s
    R[..., 0, 2] = kx * kz * v + ky * s
    R[..., 1, 0] = kx * ky * v + kz * s
    R[..., 1, 1] = ky * ky * v + c
    R[..., 1, 2] = ky * kz * v - kx * s
    R[..., 2, 0] = kx * kz * v - ky * s
    R[..., 2, 1] = ky * kz * v + kx * s
    R[..., 2, 2] = kz * kz * v + c
    return R


def matrix_from_axis_angle(axis, angle):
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
    k = as_array(axis, 'axis', (3,))
    t = as_array(angle, 'angle', ())
    n = np.linalg.norm(k, axis=-1)
    shape = np.broadcast_shapes(n.shape, t.shape)
    zero = n < AXIS_NORM_MIN
    if (np.broadcast_to(zero, shape) & (np.broadcast_to(t, shape) != 0.0)).any():
        raise ValueError(f'axis: zero-length axis (|k| < {AXIS_NORM_MIN:g}) with a non-zero '
                         'angle: the rotation is undefined')
    k = np.where(zero[..., None], np.array([0.0, 0.0, 1.0]), k / np.where(zero, 1.0, n)[..., None])
    k = np.broadcast_to(k, shape + (3,))
    return _rodrigues(k, np.broadcast_to(np.cos(t), shape), np.broadcast_to(np.sin(t), shape))


def axis_angle_from_matrix(R, check=True):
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
    R = check_rotation_matrix(R) if check else as_array(R, 'R', (3, 3))
    v = np.stack([R[..., 2, 1] - R[..., 1, 2],
                  R[..., 0, 2] - R[..., 2, 0],
                  R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    c = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    vn = np.linalg.norm(v, axis=-1)
    theta = np.arctan2(0.5 * vn, c)
    # Axis from the skew part, fine while sin(theta) is not small relative to 1 - cos(theta).
    k = v / np.where(vn > 0.0, vn, 1.0)[..., None]
    k = np.where((vn > 0.0)[..., None], k, np.array([0.0, 0.0, 1.0]))
    wide = c < 0.0
    if wide.any():
        Rw, cw, vw = R[wide], c[wide], v[wide]
        B = 0.5 * (Rw + np.swapaxes(Rw, -1, -2))
        B[..., [0, 1, 2], [0, 1, 2]] -= cw[..., None]
        i = np.argmax(B[..., [0, 1, 2], [0, 1, 2]], axis=-1)
        col = np.take_along_axis(B, i[..., None, None], axis=-1)[..., 0]
        kw = col / np.linalg.norm(col, axis=-1)[..., None]
        flip = np.einsum('...i,...i->...', kw, vw) < 0.0
        kw[flip] *= -1.0
        k = k.copy()
        k[wide] = kw
    return k, theta


def matrix_from_rotation_vector(r):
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


def rotation_vector_from_matrix(R, check=True):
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
