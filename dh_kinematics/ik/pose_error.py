"""The pose error between a reached and a target frame (one formula, ``native/ik/numeric.hpp``)."""

import numpy as np

from ..kernels.ik import pose_error_batch
from ..transforms.validation import as_array


def pose_error(T_0_reached, T_0_target):
    """Return the 6-vector error (e_p, e_o) in the base frame and its two magnitudes.

    e_p = p_target - p_reached (metres); e_o = r(R_target R_reached^T), the rotation vector
    (eq. 2.54) of the residual rotation, whose norm is the angle between the two orientations.

    Parameters
    ----------
    T_0_reached, T_0_target : array_like, shape (..., 4, 4)
        Broadcast against each other.

    Returns
    -------
    e : ndarray, shape (..., 6)
    position_error : ndarray, shape (...)
    orientation_error : ndarray, shape (...)

    """
    a = as_array(T_0_reached, 'T_0_reached', (4, 4))
    b = as_array(T_0_target, 'T_0_target', (4, 4))
    shape = np.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    a = np.ascontiguousarray(np.broadcast_to(a, shape + (4, 4)).reshape(-1, 4, 4))
    b = np.ascontiguousarray(np.broadcast_to(b, shape + (4, 4)).reshape(-1, 4, 4))
    e, ep, eo = pose_error_batch(a, b)
    return e.reshape(shape + (6,)), ep.reshape(shape), eo.reshape(shape)
