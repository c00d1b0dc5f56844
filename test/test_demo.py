"""The README's run command: node + demo joint states + live pose line, stopped with SIGINT."""

import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytestmark = pytest.mark.ros

LINE = re.compile(r'base_link -> tool: xyz = \(([-+.\d]+), ([-+.\d]+), ([-+.\d]+)\) m')


def test_run_command_shows_live_tool_pose_and_stops_on_sigint():
    import socket
    import urllib.request
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    p = subprocess.Popen([sys.executable, '-m', 'dh_kinematics.ros.demo_launch',
                          '--view-port', str(port)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines, page = [], None
    # generous: in a fresh clone this is the first node start, which compiles every kernel
    deadline = time.monotonic() + 90
    try:
        while time.monotonic() < deadline and len([ln for ln in lines if LINE.search(ln)]) < 3:
            ln = p.stdout.readline()
            if not ln:
                break
            lines.append(ln)
            if page is None and f'view: http://127.0.0.1:{port}' in ln:   # the browser view
                with urllib.request.urlopen(f'http://127.0.0.1:{port}', timeout=10) as r:
                    page = (r.status, r.read(2000).decode(errors='replace'))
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
    assert page is not None and page[0] == 200 and '<html' in page[1].lower(), (lines, page)
    assert 'Traceback' not in err, err


_CONTEXT_SHUT_DOWN_BETWEEN_WAITS = """
import rclpy
from dh_kinematics.ros.demo_launch import _spin_until_stopped
rclpy.init()
node = rclpy.create_node('demo_display_race')
rclpy.spin_once(node, timeout_sec=0.01)
context = rclpy.get_default_context()
with context.handle:
    context.handle.shutdown()    # what rclpy's signal handler does, before KeyboardInterrupt


class Running:
    def poll(self):
        return None


print('status', _spin_until_stopped(node, [Running()]))
"""


def test_a_signal_between_two_waits_of_the_display_loop_stops_it_cleanly():
    """Ctrl-C shutting the context down before spin_once makes its timer: exit status 0.

    spin_once then raises RCLError 'failed to create timer: the given context is not valid'
    before the KeyboardInterrupt arrives; that ended ``./dev run`` with a traceback and status 1
    (the run-command test above failed so in 3 of 4 full-suite runs).
    """
    proc = subprocess.run([sys.executable, '-c', _CONTEXT_SHUT_DOWN_BETWEEN_WAITS],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == ['status 0']
    assert 'RCLError' not in proc.stderr, proc.stderr


_STOP_SIGNAL_INSIDE_A_TAKE = """
import signal
import rclpy
from dh_kinematics.ros import demo_launch
rclpy.init()
node = rclpy.create_node('demo_display_take')


def interrupted_take(node, timeout_sec):
    if {signalled}:                  # the handler runs; pybind11 swallows its interrupt
        try:
            demo_launch._on_stop_signal(signal.SIGINT, None)
        except KeyboardInterrupt:
            pass
    raise RuntimeError('Unable to convert call argument 0 to Python object')


class Running:
    def poll(self):
        return None


rclpy.spin_once = interrupted_take
try:
    print('status', demo_launch._spin_until_stopped(node, [Running()]))
except RuntimeError as exc:
    print('raised', exc)
"""


@pytest.mark.parametrize('signalled, want', [(True, 'status 0'), (False, 'raised Unable')])
def test_a_signal_inside_a_take_stops_the_display_loop_and_nothing_else_does(signalled, want):
    """Ctrl-C while spin_once takes a message: the KeyboardInterrupt raised inside rclpy's C++
    comes out as pybind11's RuntimeError ('Unable to convert call argument'), the context still
    valid; seen once in ./dev run: a traceback and status 1. With the stop signal noted it is
    a stop (status 0); the same error without a stop signal is still raised.
    """
    proc = subprocess.run([sys.executable, '-c',
                           _STOP_SIGNAL_INSIDE_A_TAKE.format(signalled=signalled)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1].startswith(want), proc.stdout
