"""Input checks shared by every conversion: shape, finiteness, SO(3) and SE(3) membership.

Every public function of ``dh_kinematics.transforms`` funnels its arguments through these, so
bad input fails with a ``ValueError`` that names the argument and the defect instead of
producing silent garbage.
"""

import numpy as np

from ..kernels import transforms as _k

#: Largest accepted entry of |R^T R - I| for a matrix to count as a rotation (float32 data from
#: a sensor passes, a matrix with a scaled or sheared column does not).
ORTHONORMALITY_TOL = 1e-6

#: Largest accepted deviation of |q| from 1 for a unit quaternion.
UNIT_NORM_TOL = 1e-6


def as_array(x, name, trailing):
    """Return ``x`` as a float64 array whose last dimensions are ``trailing``.

    Parameters
    ----------
    x : array_like
        Value or batch, shape ``(..., *trailing)``.
    name : str
        Argument name used in error messages.
    trailing : tuple of int
        Required trailing shape, e.g. ``(3, 3)``; ``()`` for scalars.

    Raises
    ------
    ValueError
        Wrong shape, a value that is not a real number, or NaN / inf entries.

    """
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f'{name}: not an array of real numbers ({exc})') from None
    k = len(trailing)
    if a.shape[a.ndim - k:] != tuple(trailing) or a.ndim < k:
        want = '(..., ' + ', '.join(map(str, trailing)) + ')' if k else 'a scalar or (...)'
        raise ValueError(f'{name}: expected shape {want}, got {a.shape}')
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f'{name}: contains NaN or inf (first at index {tuple(bad.tolist())}, '
                         f'value {a[tuple(bad)]})')
    return a


def orthonormality_error(R):
    """Return max |R^T R - I| per matrix, shape ``(...)``, for R of shape ``(..., 3, 3)``."""
    E = np.matmul(np.swapaxes(R, -1, -2), R)
    E[..., [0, 1, 2], [0, 1, 2]] -= 1.0
    return np.abs(E).max(axis=(-2, -1))


def check_rotation_matrix(R, name='R', tol=ORTHONORMALITY_TOL):
    """Check that R is in SO(3): orthonormal columns (eq. 2.25, 2.26) and det R = +1.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    name : str
        Argument name used in error messages.
    tol : float
        Largest accepted entry of |R^T R - I|.

    Returns
    -------
    R : ndarray, shape (..., 3, 3), float64

    Raises
    ------
    ValueError
        Names the defect: shape, non-finite entries, non-orthonormal columns (with the error
        and the batch index), or a reflection (det = -1).

    """
    R = as_array(R, name, (3, 3))
    err = orthonormality_error(R)
    if (err > tol).any():
        i = np.unravel_index(np.argmax(err), err.shape)
        where = f' at batch index {tuple(int(j) for j in i)}' if err.ndim else ''
        raise ValueError(f'{name}: not a rotation matrix{where}: columns not orthonormal, '
                         f'max |R^T R - I| = {err[i]:.3g} > {tol:g}')
    det = np.linalg.det(R)
    if (det < 0).any():
        i = np.unravel_index(np.argmin(det), np.shape(det))
        where = f' at batch index {tuple(int(j) for j in i)}' if np.ndim(det) else ''
        raise ValueError(f'{name}: not a rotation matrix{where}: det = {float(det[i]):.3g} '
                         '(a reflection; SO(3) needs det = +1)')
    return R


def check_transform(T, name='T', tol=ORTHONORMALITY_TOL):
    """Check that T is a homogeneous transform in SE(3) (eq. 2.63).

    The upper-left 3 x 3 block must be in SO(3) and the last row exactly ``0 0 0 1``.

    Parameters
    ----------
    T : array_like, shape (..., 4, 4)
    name : str
    tol : float
        Orthonormality tolerance of the rotation block; the last row may differ from
        ``0 0 0 1`` by at most the same amount.

    Returns
    -------
    T : ndarray, shape (..., 4, 4), float64

    """
    if isinstance(T, np.ndarray) and T.dtype == np.float64:
        if T.shape == (4, 4):                   # the common cases, compiled
            if _k.transform_ok(np.ascontiguousarray(T), tol):
                return T
        elif T.ndim == 3 and T.shape[1:] == (4, 4):
            if _k.first_bad_transform(T, tol) < 0:
                return T
    T = as_array(T, name, (4, 4))
    row = np.abs(T[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=-1)
    if (row > tol).any():
        i = np.unravel_index(np.argmax(row), row.shape)
        where = f' at batch index {tuple(int(j) for j in i)}' if row.ndim else ''
        raise ValueError(f'{name}: not a homogeneous transform{where}: last row is '
                         f'{T[i][3].tolist()}, expected [0, 0, 0, 1]')
    check_rotation_matrix(T[..., :3, :3], name=f'{name}[..., :3, :3]', tol=tol)
    return T


def flat_batch(x, name, trailing):
    """Return (x as a C-contiguous float64 ``(N, *trailing)`` array, batch shape).

    For the compiled kernels: shape errors are raised here, value errors by the kernels'
    checks (then re-raised with the precise message by the numpy checks above).
    """
    if isinstance(x, np.ndarray) and x.dtype == np.float64:
        a = x
    else:
        try:
            a = np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError):
            as_array(x, name, trailing)  # raises the type error
    k = len(trailing)
    if a.ndim < k or a.shape[a.ndim - k:] != tuple(trailing):
        as_array(x, name, trailing)  # raises the shape (or type) error
    batch = a.shape[:a.ndim - k]
    return np.ascontiguousarray(a.reshape((-1,) + tuple(trailing))), batch


def raise_first_bad(check, x, name, bad):
    """Raise the precise ValueError for element ``bad`` of a batch that a kernel rejected."""
    check(x, name)
    raise ValueError(f'{name}: invalid value at flat batch index {bad}')
