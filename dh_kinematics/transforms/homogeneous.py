"""Homogeneous transforms in SE(3) (Spong sec. 2.6-2.7, eq. 2.55-2.71).

A transform T = [[R, d], [0, 1]] (eq. 2.63), shape ``(..., 4, 4)``, maps coordinates in frame 1
to frame 0: P^0 = T_1^0 P^1 (eq. 2.67). Variable names carry both frames: ``T_0_1`` is T_1^0.
"""

from typing import Tuple

import numpy as np
from numpy.typing import ArrayLike

from .quaternions import matrix_from_quaternion, quaternion_from_matrix
from .rotations import matrix_from_rot_x, matrix_from_rot_y, matrix_from_rot_z
from .validation import (as_array, check_rotation_matrix, check_transform, flat_batch,
                         ORTHONORMALITY_TOL, raise_first_bad)
from ..kernels import transforms as _k


def transform_from_rotation_translation(R: ArrayLike, d: ArrayLike,
                                        check: bool = True) -> np.ndarray:
    """Return T = [[R, d], [0, 1]] (eq. 2.63).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    d : array_like, shape (..., 3)
        Broadcast against R's batch shape.
    check : bool
        Check that R is in SO(3).

    Returns
    -------
    T : ndarray, shape (..., 4, 4)

    """
    R = check_rotation_matrix(R) if check else as_array(R, 'R', (3, 3))
    d = as_array(d, 'd', (3,))
    shape = np.broadcast_shapes(R.shape[:-2], d.shape[:-1])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = d
    T[..., 3, 3] = 1.0
    return T


def rotation_translation_from_transform(T: ArrayLike,
                                        check: bool = True) -> Tuple[np.ndarray, np.ndarray]:
    """Split T (eq. 2.63) into R, shape ``(..., 3, 3)``, and d, shape ``(..., 3)`` (copies)."""
    T = check_transform(T) if check else as_array(T, 'T', (4, 4))
    return T[..., :3, :3].copy(), T[..., :3, 3].copy()


def invert_transform(T: ArrayLike, check: bool = True) -> np.ndarray:
    """Return T^-1 = [[R^T, -R^T d], [0, 1]] (eq. 2.64), exact for any T in SE(3).

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
    check : bool
        Check that T is in SE(3); the closed form is only the inverse of such matrices.

    Returns
    -------
    T_inv : ndarray, shape (..., 4, 4)

    """
    Tf, batch = flat_batch(T, 'T', (4, 4))
    out, bad = _k.invert_transform(Tf, check, ORTHONORMALITY_TOL)
    if bad >= 0:
        raise_first_bad(check_transform, T, 'T', bad)
    return out.reshape(batch + (4, 4))


def compose_transforms(*transforms: ArrayLike) -> np.ndarray:
    """Return the product T_1 T_2 ... T_k (composition about current frames, eq. 2.62, 3.3).

    ``compose_transforms(T_0_1, T_1_2)`` is T_2^0. For a motion H about the fixed frame use
    ``compose_transforms(H, T_0_1)`` (pre-multiplication, sec. 2.7).

    Parameters
    ----------
    *transforms : array_like, each shape (..., 4, 4)
        Broadcast against each other.

    Returns
    -------
    T : ndarray, shape (..., 4, 4)

    """
    if not transforms:
        raise ValueError('compose_transforms: needs at least one transform')
    out = as_array(transforms[0], 'transforms[0]', (4, 4))
    for i, T in enumerate(transforms[1:], start=1):
        out = out @ as_array(T, f'transforms[{i}]', (4, 4))
    return out


def transform_points(T_0_1: ArrayLike, p_1: ArrayLike) -> np.ndarray:
    """Map points from frame 1 to frame 0: p^0 = R_1^0 p^1 + d_1^0 (eq. 2.55, 2.67).

    Parameters
    ----------
    T_0_1 : array_like, shape (..., 4, 4)
    p_1 : array_like, shape (..., 3)
        One point or a batch; broadcast against T's batch shape, so one transform maps
        ``(N, 3)`` points when T is ``(4, 4)``.

    Returns
    -------
    p_0 : ndarray, shape (..., 3)

    """
    T = as_array(T_0_1, 'T_0_1', (4, 4))
    p = as_array(p_1, 'p_1', (3,))
    return np.einsum('...ij,...j->...i', T[..., :3, :3], p) + T[..., :3, 3]


def transform_from_position_quaternion(position: ArrayLike, quaternion: ArrayLike,
                                       check: bool = True) -> np.ndarray:
    """Return T from a position (x, y, z) and a unit quaternion (x, y, z, w) (eq. 2.63).

    Parameters
    ----------
    position : array_like, shape (..., 3)
    quaternion : array_like, shape (..., 4)
    check : bool
        Check that the quaternion has unit norm.

    Returns
    -------
    T : ndarray, shape (..., 4, 4)

    """
    R = matrix_from_quaternion(quaternion, check=check)
    return transform_from_rotation_translation(R, position, check=False)


def position_quaternion_from_transform(T: ArrayLike,
                                       check: bool = True) -> Tuple[np.ndarray, np.ndarray]:
    """Return (position ``(..., 3)``, quaternion ``(..., 4)`` x, y, z, w with w >= 0) of T."""
    T = check_transform(T) if check else as_array(T, 'T', (4, 4))
    return T[..., :3, 3].copy(), quaternion_from_matrix(T[..., :3, :3], check=False)


def transform_from_translation(d: ArrayLike) -> np.ndarray:
    """Return the pure translation Trans(d) (eq. 2.68-2.70 combined); d shape ``(..., 3)``."""
    d = as_array(d, 'd', (3,))
    T = np.zeros(d.shape[:-1] + (4, 4))
    T[..., [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
    T[..., :3, 3] = d
    return T


def _rot(R):
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., 3, 3] = 1.0
    return T


def transform_from_rot_x(alpha: ArrayLike) -> np.ndarray:
    """Return Rot_{x,alpha} (eq. 2.68); alpha shape ``(...)`` gives ``(..., 4, 4)``."""
    return _rot(matrix_from_rot_x(alpha))


def transform_from_rot_y(beta: ArrayLike) -> np.ndarray:
    """Return Rot_{y,beta} (eq. 2.69); beta shape ``(...)`` gives ``(..., 4, 4)``."""
    return _rot(matrix_from_rot_y(beta))


def transform_from_rot_z(gamma: ArrayLike) -> np.ndarray:
    """Return Rot_{z,gamma} (eq. 2.70); gamma shape ``(...)`` gives ``(..., 4, 4)``."""
    return _rot(matrix_from_rot_z(gamma))
