"""Rotation matrices in SO(3): basic rotations, skew matrices, composition (Spong sec. 2.2-2.4).

All functions take a single value or a batch with the batch dimensions in front and return
float64 arrays: angles ``(...)`` give matrices ``(..., 3, 3)``.
"""

import numpy as np
from numpy.typing import ArrayLike

from .validation import as_array, check_rotation_matrix


def matrix_from_rot_x(theta: ArrayLike) -> np.ndarray:
    """Return the basic rotation R_{x,theta} (eq. 2.6).

    Parameters
    ----------
    theta : array_like, shape (...)
        Angle in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    """
    t = as_array(theta, 'theta', ())
    c, s = np.cos(t), np.sin(t)
    R = np.zeros(t.shape + (3, 3))
    R[..., 0, 0] = 1.0
    R[..., 1, 1] = c
    R[..., 1, 2] = -s
    R[..., 2, 1] = s
    R[..., 2, 2] = c
    return R


def matrix_from_rot_y(theta: ArrayLike) -> np.ndarray:
    """Return the basic rotation R_{y,theta} (eq. 2.7); shapes as in :func:`matrix_from_rot_x`."""
    t = as_array(theta, 'theta', ())
    c, s = np.cos(t), np.sin(t)
    R = np.zeros(t.shape + (3, 3))
    R[..., 0, 0] = c
    R[..., 0, 2] = s
    R[..., 1, 1] = 1.0
    R[..., 2, 0] = -s
    R[..., 2, 2] = c
    return R


def matrix_from_rot_z(theta: ArrayLike) -> np.ndarray:
    """Return the basic rotation R_{z,theta} (eq. 2.2); shapes as in :func:`matrix_from_rot_x`."""
    t = as_array(theta, 'theta', ())
    c, s = np.cos(t), np.sin(t)
    R = np.zeros(t.shape + (3, 3))
    R[..., 0, 0] = c
    R[..., 0, 1] = -s
    R[..., 1, 0] = s
    R[..., 1, 1] = c
    R[..., 2, 2] = 1.0
    return R


def skew(v: ArrayLike) -> np.ndarray:
    """Return the skew-symmetric matrix S(v) with S(v) w = v x w.

    Parameters
    ----------
    v : array_like, shape (..., 3)

    Returns
    -------
    S : ndarray, shape (..., 3, 3)

    """
    v = as_array(v, 'v', (3,))
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1] = -v[..., 2]
    S[..., 0, 2] = v[..., 1]
    S[..., 1, 0] = v[..., 2]
    S[..., 1, 2] = -v[..., 0]
    S[..., 2, 0] = -v[..., 1]
    S[..., 2, 1] = v[..., 0]
    return S


def vector_from_skew(S: ArrayLike, tol: float = 1e-9) -> np.ndarray:
    """Return v from a skew-symmetric S = S(v), the inverse of :func:`skew`.

    Parameters
    ----------
    S : array_like, shape (..., 3, 3)
    tol : float
        Largest accepted entry of |S + S^T|.

    Returns
    -------
    v : ndarray, shape (..., 3)

    """
    S = as_array(S, 'S', (3, 3))
    asym = np.abs(S + np.swapaxes(S, -1, -2)).max(initial=0.0)
    if asym > tol:
        raise ValueError(f'S: not skew-symmetric, max |S + S^T| = {asym:.3g} > {tol:g}')
    return np.stack([S[..., 2, 1], S[..., 0, 2], S[..., 1, 0]], axis=-1)


def similarity_transform(A: ArrayLike, R_0_1: ArrayLike) -> np.ndarray:
    """Express a linear map A given in frame 0 in frame 1: B = (R_1^0)^-1 A R_1^0 (eq. 2.12).

    Parameters
    ----------
    A : array_like, shape (..., 3, 3)
        Matrix of the linear transformation in frame 0.
    R_0_1 : array_like, shape (..., 3, 3)
        Rotation R_1^0 of frame 1 relative to frame 0.

    Returns
    -------
    B : ndarray, shape (..., 3, 3)

    """
    A = as_array(A, 'A', (3, 3))
    R = check_rotation_matrix(R_0_1, 'R_0_1')
    return np.swapaxes(R, -1, -2) @ A @ R


def compose_about_current_frame(R_0_1: ArrayLike, R_1_2: ArrayLike) -> np.ndarray:
    """Rotate by R_1_2 about the current frame: R_2^0 = R_1^0 R (post-multiply, eq. 2.17/2.22).

    Parameters
    ----------
    R_0_1 : array_like, shape (..., 3, 3)
        Orientation of the current frame 1 relative to the fixed frame 0.
    R_1_2 : array_like, shape (..., 3, 3)
        Rotation performed about the axes of the current frame.

    Returns
    -------
    R_0_2 : ndarray, shape (..., 3, 3)

    """
    return check_rotation_matrix(R_0_1, 'R_0_1') @ check_rotation_matrix(R_1_2, 'R_1_2')


def compose_about_fixed_frame(R_0_1: ArrayLike, R: ArrayLike) -> np.ndarray:
    """Rotate by R about the fixed frame 0: R_2^0 = R R_1^0 (pre-multiply, eq. 2.20/2.23).

    Parameters
    ----------
    R_0_1 : array_like, shape (..., 3, 3)
        Orientation of the current frame 1 relative to the fixed frame 0.
    R : array_like, shape (..., 3, 3)
        Rotation performed about the axes of the fixed frame 0.

    Returns
    -------
    R_0_2 : ndarray, shape (..., 3, 3)

    """
    return check_rotation_matrix(R, 'R') @ check_rotation_matrix(R_0_1, 'R_0_1')


def project_to_so3(M: ArrayLike) -> np.ndarray:
    """Return the rotation matrix nearest to M in the Frobenius norm (polar decomposition).

    Use it to re-orthonormalize a matrix that drifted, e.g. after many products or when it
    came from float32 data. M = U S V^T gives R = U diag(1, 1, det(U V^T)) V^T.

    Parameters
    ----------
    M : array_like, shape (..., 3, 3)
        Nearly orthonormal matrix; it must have full rank.

    Returns
    -------
    R : ndarray, shape (..., 3, 3), in SO(3)

    """
    M = as_array(M, 'M', (3, 3))
    U, S, Vt = np.linalg.svd(M)
    if (S[..., -1] <= 1e-12 * np.maximum(S[..., 0], 1e-300)).any():
        raise ValueError('M: rank-deficient matrix, there is no nearest rotation')
    d = np.sign(np.linalg.det(U @ Vt))
    U = U.copy()
    U[..., :, 2] *= d[..., None]
    return U @ Vt
