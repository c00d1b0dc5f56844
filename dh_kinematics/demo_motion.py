"""A demo motion: a smooth trajectory inside the joint limits of a robot (no ROS).

Each joint follows q_i(t) = c_i + r_i sin(2 pi f_i t + phi_i) with centre c_i and amplitude
r_i = 0.4 x the (range clipped to +-pi) half-width, so it never leaves its limits. Used by the
demo joint-state publisher and the benchmarks.
"""

import numpy as np

from .robot import Robot


def demo_trajectory(robot: Robot, t: float) -> np.ndarray:
    """Return q(t), shape (n,): smooth, periodic, within the limits."""
    lo = np.maximum(robot.lower, -np.pi)
    hi = np.minimum(robot.upper, np.pi)
    c, r = (lo + hi) / 2, 0.4 * (hi - lo) / 2
    k = np.arange(robot.n)
    f = 0.05 + 0.02 * k
    return c + r * np.sin(2 * np.pi * f * t + 0.7 * k)
