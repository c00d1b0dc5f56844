"""The demo motion stays within the limits and moves every joint."""

import numpy as np

from dh_kinematics.demo_motion import demo_trajectory
from dh_kinematics.robot_yaml import load_robot


def test_demo_trajectory_stays_within_limits_and_moves():
    for name in ('ur5e', 'panda', 'iiwa14', 'scara', 'stanford_arm'):
        r = load_robot(name)
        Q = np.array([demo_trajectory(r, t) for t in np.linspace(0, 120, 2000)])
        assert r.within_limits(Q).all(), name
        span = np.minimum(r.upper, np.pi) - np.maximum(r.lower, -np.pi)
        assert (Q.max(axis=0) - Q.min(axis=0) > 0.3 * span).all(), name
