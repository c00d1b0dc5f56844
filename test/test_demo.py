"""The README's run command: node + demo joint states + live pose line, stopped with SIGINT."""

import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.ros.demo import demo_trajectory

pytestmark = pytest.mark.ros

LINE = re.compile(r'base_link -> tool: xyz = \(([-+.\d]+), ([-+.\d]+), ([-+.\d]+)\) m')


def test_demo_trajectory_stays_within_limits_and_moves():
    for name in ('ur5e', 'panda', 'iiwa14', 'scara', 'stanford_arm'):
        r = load_robot(name)
        Q = np.array([demo_trajectory(r, t) for t in np.linspace(0, 120, 2000)])
        assert r.within_limits(Q).all(), name
        span = np.minimum(r.upper, np.pi) - np.maximum(r.lower, -np.pi)
        assert (Q.max(axis=0) - Q.min(axis=0) > 0.3 * span).all(), name


def test_run_command_shows_live_tool_pose_and_stops_on_sigint():
    p = subprocess.Popen([sys.executable, '-m', 'dh_kinematics.ros.demo_launch'],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = []
    # generous: in a fresh clone this is the first node start, which compiles every kernel
    deadline = time.monotonic() + 90
    try:
        while time.monotonic() < deadline and len([ln for ln in lines if LINE.search(ln)]) < 3:
            ln = p.stdout.readline()
            if not ln:
                break
            lines.append(ln)
    finally:
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
    lines += out.splitlines()
    poses = [LINE.search(ln) for ln in lines if LINE.search(ln)]
    assert len(poses) >= 3, (lines, err)
    # every shown position is one the UR5e can reach, and the pose changes over time
    xyz = np.array([[float(g) for g in m.groups()] for m in poses])
    assert (np.linalg.norm(xyz, axis=1) < 1.1).all()
    assert np.abs(np.diff(xyz, axis=0)).max() > 1e-4
    assert p.returncode == 0, err
    assert 'dh_kinematics demo stopped' in out
    assert 'Traceback' not in err, err
