"""Node start-up: time from starting the process to its first /tf and to a served IK request.

This process publishes JointState at 100 Hz from the moment it starts the node, and records
when the first /tf arrives (the node loaded the robot, ran every kernel once and streams) and
when the first SolveIK call succeeds. ``--build LABEL=COMMAND`` adds another build (a shell
command that starts its node; ROS arguments are appended), so that builds are compared in one
run; runs alternate between the builds. Median, min and max of ``--runs`` starts each.

    python bench/bench_node_start.py --build 'numba=PYTHONPATH=/tmp/base:... python -m ...'
"""

import argparse
import os
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from common import NodeUnderTest  # noqa: E402


def one_start(node, pub, ik, make_state, request, cmd, robot, timeout=120.0):
    """Return (s to first /tf, s to first successful IK reply) of one fresh node process."""
    import rclpy
    from tf2_msgs.msg import TFMessage
    first = []
    sub = node.create_subscription(TFMessage, '/tf', lambda m: first or first.append(
        time.monotonic()), 10)
    t0 = time.monotonic()
    under_test = NodeUnderTest(robot, cmd=cmd)
    t_ik = None
    future = None
    next_pub = t0
    try:
        while time.monotonic() - t0 < timeout and (not first or t_ik is None):
            now = time.monotonic()
            if now >= next_pub:
                pub.publish(make_state())
                next_pub = now + 0.01
            if future is None and ik.service_is_ready():
                future = ik.call_async(request)
            rclpy.spin_once(node, timeout_sec=0.002)
            if t_ik is None and future is not None and future.done():
                r = future.result()
                if r is not None and r.error_code.val == r.error_code.SUCCESS:
                    t_ik = time.monotonic()
                else:
                    future = None
            if under_test.proc.poll() is not None:
                raise RuntimeError('node exited: ' + ''.join(under_test.log[-20:]))
    finally:
        under_test.stop()
        node.destroy_subscription(sub)
    if not first or t_ik is None:
        raise RuntimeError('node did not stream and serve within the timeout')
    return first[0] - t0, t_ik - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--robot', default='iiwa14')
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--build', action='append', default=[],
                    help='LABEL=COMMAND of another build (repeatable)')
    args = ap.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    from sensor_msgs.msg import JointState
    from dh_kinematics_interfaces.srv import SolveIK
    from dh_kinematics.kinematics import end_pose
    from dh_kinematics.robot_yaml import load_robot
    from dh_kinematics.ros.conversions import pose_from_matrix

    robot = load_robot(args.robot)
    builds = [('this checkout', None)]
    for b in args.build:
        label, cmd = b.split('=', 1)
        builds.append((label, ['bash', '-c', cmd + ' "$@"', 'node']))
    rclpy.init()
    node = rclpy.create_node('bench_node_start')
    pub = node.create_publisher(JointState, 'joint_states', 10)
    ik = node.create_client(SolveIK, '/dh_kinematics/solve_ik')
    q = robot.q_middle

    def make_state():
        m = JointState()
        m.header.stamp = node.get_clock().now().to_msg()
        m.name = list(robot.joint_names)
        m.position = [float(v) for v in q]
        return m

    request = SolveIK.Request()
    request.target.header.frame_id = robot.base_frame
    request.target.pose = pose_from_matrix(end_pose(robot, q))
    request.timeout.nanosec = 500_000_000
    times = {label: [] for label, _ in builds}
    try:
        for _ in range(args.runs):
            for label, cmd in builds:
                times[label].append(one_start(node, pub, ik, make_state, request, cmd,
                                              args.robot))
                time.sleep(1.0)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    print(f'| {args.robot}, {args.runs} starts | first /tf: median (min-max) | first IK '
          'reply: median (min-max) |')
    print('|---|---|---|')
    for label, ts in times.items():
        cells = []
        for k in range(2):
            v = [t[k] for t in ts]
            cells.append(f'{statistics.median(v):.2f} s ({min(v):.2f}-{max(v):.2f})')
        print(f'| {label} | ' + ' | '.join(cells) + ' |')


if __name__ == '__main__':
    main()
