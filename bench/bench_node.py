"""Node throughput and latency: JointState in, TFMessage out, measured from another process.

Starts ``dh_kinematics_node`` (default robot iiwa14, 7 DOF) as a child process, publishes
JointState at a fixed rate from this process (stamp = send time), and receives /tf and
~/end_effector_pose here. Reports messages sent / received, end-to-end latency (receive time
minus stamp) p50 / p99 / max, the node's CPU use, and the IK service round trip. ``--sweep``
raises the rate until messages are lost or p99 exceeds 1 ms.

    python bench/bench_node.py --seconds 60 --rate 1000
"""

import argparse
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from common import (call_service, cpu_seconds, freeze_gc, NodeUnderTest,  # noqa: E402
                    run_rate, TfLatencyProbe)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--robot', default='iiwa14')
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--seconds', type=float, default=60.0)
    ap.add_argument('--sweep', action='store_true', help='find the highest sustained rate')
    ap.add_argument('--ik-calls', type=int, default=200)
    ap.add_argument('--stream-priority', type=int, default=0,
                    help="the node's stream_priority parameter (SCHED_FIFO, 0: off)")
    ap.add_argument('--node-cmd', help='a shell command that runs another build of the node '
                    '(for a comparison in the same run); ROS arguments are appended')
    args = ap.parse_args(argv)

    sys.setswitchinterval(1e-4)  # the receiver thread must not wait 5 ms for the GIL
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    from sensor_msgs.msg import JointState
    from dh_kinematics_interfaces.srv import SolveIK
    from moveit_msgs.srv import GetPositionIK
    from dh_kinematics.kinematics import end_pose
    from dh_kinematics.robot_yaml import load_robot
    from dh_kinematics.ros.conversions import pose_from_matrix

    robot = load_robot(args.robot)
    cmd = ['bash', '-c', args.node_cmd + ' "$@"', 'node'] if args.node_cmd else None
    under_test = NodeUnderTest(args.robot, args.stream_priority, cmd=cmd)
    rclpy.init()
    node = rclpy.create_node('bench_node_client')
    probe = TfLatencyProbe('bench_node_receiver')
    pub = node.create_publisher(JointState, 'joint_states', 1000)
    ik = node.create_client(SolveIK, '/dh_kinematics/solve_ik')
    try:
        assert ik.wait_for_service(timeout_sec=30), 'node did not start'
        deadline = time.monotonic() + 10
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        run_rate(pub, robot, 200, 1.0, probe)  # warm-up
        freeze_gc()
        rates = [args.rate] if not args.sweep else [500, 1000, 2000, 3000, 4000, 6000, 8000]
        print('| rate (Hz) | seconds | sent | received | p50 latency | p99 latency | max | '
              'node CPU |\n|---|---|---|---|---|---|---|---|')
        best = None
        for rate in rates:
            c0, w0 = cpu_seconds(under_test.pid), time.monotonic()
            s = run_rate(pub, robot, rate, args.seconds, probe)
            cpu = (cpu_seconds(under_test.pid) - c0) / (time.monotonic() - w0)
            print(f'| {rate:.0f} | {args.seconds:g} | {s["sent"]} | {s["received"]} | '
                  f'{s["p50_us"]:.0f} us | {s["p99_us"]:.0f} us | {s["max_us"]:.0f} us | '
                  f'{100 * cpu:.0f} % |', flush=True)
            if s['received'] == s['sent']:
                best = rate
            elif args.sweep:
                break
        if args.sweep:
            print(f'\nhighest rate with no message lost: {best} Hz')
        rng = np.random.default_rng(0)
        lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
        n_ik = max(args.ik_calls, 0)
        targets = [(end_pose(robot, rng.uniform(lo, hi)), rng.uniform(lo, hi))
                   for _ in range(n_ik)]
        moveit = node.create_client(GetPositionIK, '/dh_kinematics/moveit/compute_ik') \
            if not args.node_cmd else None
        kinds = ['SolveIK'] + (['GetPositionIK (MoveIt)'] if moveit is not None else [])
        times = {k: [] for k in kinds}
        ok = dict.fromkeys(kinds, 0)
        for n, (T, seed) in enumerate(targets):
            # interleaved, the order alternating: both see the same machine
            for kind in (kinds if n % 2 else kinds[::-1]):
                if kind == 'SolveIK':
                    req, cli = SolveIK.Request(), ik
                    req.target.pose = pose_from_matrix(T)
                    js = req.seed
                    req.timeout.nanosec = 50_000_000
                else:
                    req, cli = GetPositionIK.Request(), moveit
                    r = req.ik_request
                    r.group_name, r.ik_link_name = robot.name, robot.frame_names[-1]
                    r.pose_stamped.header.frame_id = robot.base_frame
                    r.pose_stamped.pose = pose_from_matrix(T)
                    r.avoid_collisions = True
                    r.timeout.nanosec = 50_000_000
                    js = r.robot_state.joint_state
                js.name, js.position = list(robot.joint_names), [float(v) for v in seed]
                t0 = time.perf_counter()
                res = call_service(node, cli, req)
                times[kind].append(time.perf_counter() - t0)
                ok[kind] += res.error_code.val == 1
        rows = [f'| {k} | {ok[k]} of {n_ik} | {np.median(times[k]) * 1e3:.2f} ms | '
                f'{np.percentile(times[k], 95) * 1e3:.2f} ms |' for k in kinds if times[k]]
        if n_ik:
            print(f'\nIK service round trip ({n_ik} random reachable targets, random seeds, '
                  '50 ms timeout, the same targets for both):\n\n| service | solved | median '
                  '| p95 |\n|---|---|---|---|\n' + '\n'.join(rows))
    finally:
        probe.close()
        node.destroy_node()
        rclpy.try_shutdown()
        under_test.stop(timeout=10)
        # the node's own accounting over the whole run (warm-up included): where any loss was
        print(f'\nnode log: {under_test.counts()}')


if __name__ == '__main__':
    main()
