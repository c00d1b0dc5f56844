"""The README's run command: the node + the demo joint-state source + a live tool-pose line.

Starts the installed ``dh_kinematics_node`` (or ``python -m dh_kinematics.ros.main`` where it
is not installed) and ``demo_joint_states`` as child processes, prints the end-effector pose
as it arrives (one line refreshed in place on a terminal, one line a second otherwise), serves
the browser view of the arm following the joint states (:mod:`dh_kinematics.view`, where viser
is installed; ``--no-view`` turns it off), and stops everything cleanly on Ctrl-C.
"""

import argparse
import signal
import subprocess
import sys
import time

from geometry_msgs.msg import PoseStamped
import rclpy
from rclpy.executors import ExternalShutdownException

from .executables import command
from .stop_signals import ignore_stop_signals
from ..robot_yaml import DEFAULT_ROBOT


def format_pose(msg):
    """Return one line: frame, position (m) and quaternion (x, y, z, w)."""
    p, o = msg.pose.position, msg.pose.orientation
    return (f'{msg.header.frame_id} -> tool: xyz = ({p.x:+.4f}, {p.y:+.4f}, {p.z:+.4f}) m  '
            f'q_xyzw = ({o.x:+.4f}, {o.y:+.4f}, {o.z:+.4f}, {o.w:+.4f})')


#: The stop signal received (SIGINT / SIGTERM), once one is.
_stopped_by = None


def _on_stop_signal(signum, frame):
    """Note the stop, then raise KeyboardInterrupt to end the display loop."""
    global _stopped_by
    _stopped_by = signum
    raise KeyboardInterrupt


def _spin_until_stopped(node, children):
    """Spin until Ctrl-C / SIGTERM (return 0) or until a child exits (return its status)."""
    try:
        while all(c.poll() is None for c in children):
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except Exception:  # noqa: B902 -- e.g. RCLError 'failed to create timer'
        # the signal shut the context down between two waits of spin_once, or its
        # KeyboardInterrupt was raised inside rclpy's C++ (pybind11 turns it into a
        # RuntimeError 'Unable to convert call argument ...' while taking a message)
        if rclpy.ok() and _stopped_by is None:
            raise
        return 0
    code = next(c.returncode for c in children if c.poll() is not None)
    print(f'\na child process exited with status {code}', file=sys.stderr)
    return code


def _start_view(node, robot_name, port):
    """Serve the view following /joint_states; return the server, or None (a line why)."""
    try:
        from .follow import subscribe
        from ..robot_yaml import load_robot
        from ..view import serve
        server, view = serve(load_robot(robot_name), port=port)
    except (RuntimeError, OSError, ValueError) as exc:   # viser missing, no host, bad robot
        print(f'(no browser view: {exc}; --no-view hides this)', flush=True)
        return None
    subscribe(node, view)
    print(f'view: http://127.0.0.1:{server.get_port()}  (the arm, live; drag the tool for IK)',
          flush=True)
    return server


def main(argv=None):
    """Run the demo until SIGINT / SIGTERM."""
    ap = argparse.ArgumentParser(description='dh_kinematics demo: node + demo joint states')
    ap.add_argument('--robot', default=DEFAULT_ROBOT, help='shipped robot name or YAML path')
    ap.add_argument('--rate', type=float, default=50.0, help='demo joint-state rate, Hz')
    ap.add_argument('--no-view', action='store_true', help='no browser view')
    ap.add_argument('--view-port', type=int, default=8080, help='browser view port')
    args, ros_args = ap.parse_known_args(argv)
    robot_arg = ['-p', f'robot_config:={args.robot}']
    # own sessions: Ctrl-C reaches only this process, which stops each child exactly once
    children = [
        subprocess.Popen(command('dh_kinematics_node') +
                         ['--ros-args', *robot_arg, *ros_args], start_new_session=True),
        subprocess.Popen(command('demo_joint_states') +
                         ['--ros-args', *robot_arg, '-p', f'rate:={args.rate}'],
                         start_new_session=True),
    ]
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _on_stop_signal)
    rclpy.init()
    node = rclpy.create_node('dh_kinematics_demo_display')
    tty = sys.stdout.isatty()
    state = {'n': 0, 'last': 0.0}

    def show(msg):
        state['n'] += 1
        now = time.monotonic()
        if tty:
            sys.stdout.write('\r' + format_pose(msg) + f'  [{state["n"]} poses]\x1b[K')
            sys.stdout.flush()
        elif now - state['last'] >= 1.0:
            state['last'] = now
            print(format_pose(msg), flush=True)

    node.create_subscription(PoseStamped, '/dh_kinematics/end_effector_pose', show, 10)
    print(f'dh_kinematics demo: robot {args.robot}; Ctrl-C to stop', flush=True)
    server = None if args.no_view else _start_view(node, args.robot, args.view_port)
    try:
        code = _spin_until_stopped(node, children)
    finally:
        ignore_stop_signals()  # stop each child exactly once, whatever arrives meanwhile
        for c in children:
            if c.poll() is None:
                c.send_signal(signal.SIGINT)
        for c in children:
            try:
                c.wait(timeout=10)
            except subprocess.TimeoutExpired:
                c.kill()
        node.destroy_node()
        rclpy.try_shutdown()
        if server is not None:
            from ..view import stop
            stop(server)
        if tty:
            print()
    print('dh_kinematics demo stopped', flush=True)
    return code


if __name__ == '__main__':
    sys.exit(main())
