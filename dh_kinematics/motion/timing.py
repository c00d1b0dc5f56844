"""Times of a joint path: each step at the pace of its slowest joint's velocity limit.

Not MoveIt's time-optimal parameterization (TOTG, which needs acceleration limits that a DH
table does not give): step k takes dt_k = max_i |q_{k,i} - q_{k-1,i}| / (s v_i), v_i joint
i's velocity limit (:data:`DEFAULT_VELOCITY` where the robot file gives none) and s the
velocity scaling factor in (0, 1] (others mean 1, as MoveIt reads them). Velocities are the
central differences of the positions at those times (zero at both ends), accelerations the
differences of the velocities.
"""

from typing import NamedTuple

import numpy as np

from ..robot import Robot

#: A joint's velocity limit where the robot file gives none (rad/s, or m/s).
DEFAULT_VELOCITY = 1.0


class Timing(NamedTuple):
    """``t`` (K,) seconds from the start; ``qd``, ``qdd`` (K, n)."""

    t: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def velocity_limits(robot: Robot) -> np.ndarray:
    """Return each joint's velocity limit (n,), :data:`DEFAULT_VELOCITY` where none is given."""
    return np.array([j.velocity if j.velocity and j.velocity > 0 else DEFAULT_VELOCITY
                     for j in robot.joints])


def path_timing(robot: Robot, Q: np.ndarray, scaling: float = 1.0) -> Timing:
    """Return the times, velocities and accelerations of the joint path Q (K, n)."""
    s = scaling if 0.0 < scaling <= 1.0 else 1.0
    K = len(Q)
    t, qd, qdd = np.zeros(K), np.zeros_like(Q), np.zeros_like(Q)
    if K < 2:
        return Timing(t, qd, qdd)
    dt = (np.abs(np.diff(Q, axis=0)) / (s * velocity_limits(robot))).max(axis=1)
    dt = np.maximum(dt, 1e-6)                     # a step that does not move: 1 us
    t[1:] = np.cumsum(dt)
    qd[1:-1] = (Q[2:] - Q[:-2]) / (t[2:] - t[:-2])[:, None]
    qdd[1:] = np.diff(qd, axis=0) / dt[:, None]
    return Timing(t, qd, qdd)
