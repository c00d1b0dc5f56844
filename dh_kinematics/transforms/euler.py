"""Euler ZYZ and roll-pitch-yaw angles (Spong sec. 2.5.1-2.5.2).

Note on ``atan2``: the book writes atan2(x, y) for the angle whose cosine is proportional to x
and sine to y (Appendix A); numpy's ``arctan2(y, x)`` takes the arguments the other way round.
The formulas below are the book's, written with numpy's argument order.
"""

import numpy as np
from numpy.typing import ArrayLike

from .validation import (as_array, check_rotation_matrix, flat_batch, ORTHONORMALITY_TOL,
                         raise_first_bad)
from ..kernels import transforms as _k

#: Below this value of sin(theta) (ZYZ) or cos(pitch) (RPY) the first angle is set to 0.
SINGULAR_TOL = 1e-15


def matrix_from_euler_zyz(angles: ArrayLike) -> np.ndarray:
    """Return R_ZYZ = R_{z,phi} R_{y,theta} R_{z,psi} (eq. 2.27).

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        (phi, theta, psi) in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    """
    a, batch = flat_batch(angles, 'angles', (3,))
    R, bad = _k.matrix_from_euler_zyz(a)
    if bad >= 0:
        raise_first_bad(lambda x, n: as_array(x, n, (3,)), angles, 'angles', bad)
    return R.reshape(batch + (3, 3))


def euler_zyz_from_matrix(R: ArrayLike, check: bool = True) -> np.ndarray:
    """Return the ZYZ Euler angles (phi, theta, psi) of R (eq. 2.29, 2.31, 2.32, 2.36, 2.38).

    Of the two solutions the one with sin(theta) >= 0 is returned (eq. 2.29), so theta is in
    [0, pi] and phi, psi in (-pi, pi]. In the singular case sin(theta) = 0 (eq. 2.35; here
    hypot(r13, r23) < SINGULAR_TOL) only
    phi + psi (theta = 0, eq. 2.36) or phi - psi (theta = pi, eq. 2.38) is determined; the book's
    convention phi = 0 is used and psi carries the whole rotation.

    For accuracy near the singularity psi is not taken from r31, r32 (eq. 2.32, which loses all
    digits when sin(theta) is tiny) but from R_{z,-phi} R = R_{y,theta} R_{z,psi}, whose second
    row is (sin psi, cos psi, 0) for any theta; theta comes from its third column. Both are the
    book's equations when sin(theta) > 0, and R is reproduced to rounding error everywhere.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    check : bool
        Check that R is in SO(3) (raises ValueError otherwise).

    Returns
    -------
    angles : ndarray, shape (..., 3)

    """
    Rf, batch = flat_batch(R, 'R', (3, 3))
    out, bad = _k.euler_zyz_from_matrix(Rf, check, ORTHONORMALITY_TOL, SINGULAR_TOL)
    if bad >= 0:
        raise_first_bad(check_rotation_matrix, R, 'R', bad)
    return out.reshape(batch + (3,))


def matrix_from_rpy(rpy: ArrayLike) -> np.ndarray:
    """Return R_XYZ = R_{z,yaw} R_{y,pitch} R_{x,roll} (eq. 2.39).

    The book calls the angle about x_0 yaw (psi) and the one about z_0 roll (phi); ROS and URDF
    call the angle about x roll and the one about z yaw. The matrix is the same: rotations about
    the fixed x, then y, then z axis. Here ``rpy = (about x, about y, about z)`` as in URDF.

    Parameters
    ----------
    rpy : array_like, shape (..., 3)
        (roll about x, pitch about y, yaw about z) in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    """
    a = as_array(rpy, 'rpy', (3,))
    cx, sx = np.cos(a[..., 0]), np.sin(a[..., 0])
    cy, sy = np.cos(a[..., 1]), np.sin(a[..., 1])
    cz, sz = np.cos(a[..., 2]), np.sin(a[..., 2])
    R = np.empty(a.shape[:-1] + (3, 3))
    R[..., 0, 0] = cz * cy
    R[..., 0, 1] = -sz * cx + cz * sy * sx
    R[..., 0, 2] = sz * sx + cz * sy * cx
    R[..., 1, 0] = sz * cy
    R[..., 1, 1] = cz * cx + sz * sy * sx
    R[..., 1, 2] = -cz * sx + sz * sy * cx
    R[..., 2, 0] = -sy
    R[..., 2, 1] = cy * sx
    R[..., 2, 2] = cy * cx
    return R


def rpy_from_matrix(R: ArrayLike, check: bool = True) -> np.ndarray:
    """Return (roll about x, pitch about y, yaw about z) of R, the inverse of eq. 2.39.

    Pitch is in [-pi/2, pi/2], roll and yaw in (-pi, pi]. At gimbal lock (cos(pitch) = 0) only
    roll - yaw (pitch = pi/2) or roll + yaw (pitch = -pi/2) is determined: yaw = 0 is chosen, as
    the book chooses phi = 0 for ZYZ. As there, roll and pitch come from R_{z,-yaw} R =
    R_{y,pitch} R_{x,roll} so that R is reproduced to rounding error near the singularity too.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    check : bool
        Check that R is in SO(3).

    Returns
    -------
    rpy : ndarray, shape (..., 3)

    """
    R = check_rotation_matrix(R) if check else as_array(R, 'R', (3, 3))
    r11, r21 = R[..., 0, 0], R[..., 1, 0]
    singular = np.hypot(r11, r21) < SINGULAR_TOL
    yaw = np.where(singular, 0.0, np.arctan2(r21, r11))
    cz, sz = np.cos(yaw), np.sin(yaw)
    pitch = np.arctan2(-R[..., 2, 0], np.abs(cz * r11 + sz * r21))
    roll = np.arctan2(sz * R[..., 0, 2] - cz * R[..., 1, 2],
                      cz * R[..., 1, 1] - sz * R[..., 0, 1])
    return np.stack([roll, pitch, yaw], axis=-1)
