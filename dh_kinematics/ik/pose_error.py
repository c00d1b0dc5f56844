"""The pose error between a reached and a target frame, written once for every IK solver."""

import numpy as np

from ..transforms.axis_angle import rotation_vector_from_matrix


def pose_error(T_0_reached, T_0_target):
    """Return the 6-vector error (e_p, e_o) in the base frame and its two magnitudes.

    e_p = p_target - p_reached (metres); e_o = r(R_target R_reached^T), the rotation vector
    (eq. 2.54) of the residual rotation, whose norm is the angle between the two orientations.

    Parameters
    ----------
    T_0_reached, T_0_target : ndarray, shape (..., 4, 4)

    Returns
    -------
    e : ndarray, shape (..., 6)
    position_error : ndarray, shape (...)
    orientation_error : ndarray, shape (...)

    """
    e_p = T_0_target[..., :3, 3] - T_0_reached[..., :3, 3]
    R_res = T_0_target[..., :3, :3] @ np.swapaxes(T_0_reached[..., :3, :3], -1, -2)
    e_o = rotation_vector_from_matrix(R_res, check=False)
    return (np.concatenate([e_p, e_o], axis=-1), np.linalg.norm(e_p, axis=-1),
            np.linalg.norm(e_o, axis=-1))
