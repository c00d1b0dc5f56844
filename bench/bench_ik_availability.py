"""IK availability: ordinary requests while other clients keep long searches in flight.

Starts ``dh_kinematics_node`` on the Panda (numerical IK) as a child process. ``--long``
clients each keep one ``--long-timeout`` s search with ``prefer: manipulability`` (which
searches until its deadline) in flight, re-issued as soon as it is answered. Meanwhile this
process sends ``--short`` ordinary requests (random reachable targets, random seeds, 0.05 s
timeout, closest to seed) one after another, and between them a ComputeFK call and a
get_parameters call. Reports, per kind, how many were answered and how, and the round trips.
Goal (issue 13): with 3 clients each keeping a 10 s search in flight, 20 of 20 ordinary
requests come back SUCCESS within 0.25 s, and the other services keep answering.

    python bench/bench_ik_availability.py --long 3 --long-timeout 10 --short 20
"""

import argparse
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from common import NodeUnderTest, spin_for  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--robot', default='panda',
                    help='robot name or YAML; it must have no closed form for the searches to '
                    'last (the shipped Panda has one since issue 16, by its free joint 7: use '
                    'a variant such as test/ros_helpers.numeric_panda writes)')
    ap.add_argument('--long', type=int, default=3, help='clients keeping a long search')
    ap.add_argument('--long-timeout', type=float, default=10.0)
    ap.add_argument('--short', type=int, default=20, help='ordinary requests to time')
    ap.add_argument('--gap', type=float, default=0.2, help='seconds between ordinary requests')
    ap.add_argument('--node-cmd', help='a shell command that runs another build of the node '
                    '(for a comparison in the same run); ROS arguments are appended')
    args = ap.parse_args(argv)
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    from rcl_interfaces.srv import GetParameters
    from dh_kinematics_interfaces.srv import ComputeFK, SolveIK
    from dh_kinematics.kinematics import end_pose
    from dh_kinematics.robot_yaml import load_robot
    from dh_kinematics.ros.conversions import pose_from_matrix

    robot = load_robot(args.robot)
    rng = np.random.default_rng(1)
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)

    def request(timeout, prefer):
        req = SolveIK.Request()
        req.target.pose = pose_from_matrix(end_pose(robot, rng.uniform(lo, hi)))
        req.seed.name = list(robot.joint_names)
        req.seed.position = [float(v) for v in rng.uniform(lo, hi)]
        req.timeout.sec, req.timeout.nanosec = divmod(int(round(timeout * 1e9)), 1_000_000_000)
        req.prefer = prefer
        return req

    under_test = NodeUnderTest(args.robot, cmd=['bash', '-c', args.node_cmd + ' "$@"', 'node']
                               if args.node_cmd else None)
    rclpy.init()
    node = rclpy.create_node('bench_ik_availability')
    ik = node.create_client(SolveIK, '/dh_kinematics/solve_ik')
    fk = node.create_client(ComputeFK, '/dh_kinematics/compute_fk')
    get = node.create_client(GetParameters, '/dh_kinematics/get_parameters')
    long_codes, short, others = {}, [], []
    try:
        assert ik.wait_for_service(timeout_sec=60), 'node did not start'
        in_flight = [(ik.call_async(request(args.long_timeout, 2)), time.monotonic())
                     for _ in range(args.long)]
        spin_for(node, 0.5)    # the long searches are running
        for _ in range(args.short):
            t0 = time.monotonic()
            f = ik.call_async(request(0.05, 0))
            rclpy.spin_until_future_complete(node, f, timeout_sec=5.0)
            short.append((time.monotonic() - t0, f.result().error_code.val if f.done() else
                          None))
            for cli, req in ((fk, ComputeFK.Request(robot_state=request(0.05, 0).seed)),
                             (get, GetParameters.Request(names=['max_ik_timeout']))):
                t0 = time.monotonic()
                g = cli.call_async(req)
                rclpy.spin_until_future_complete(node, g, timeout_sec=5.0)
                others.append((time.monotonic() - t0, g.done()))
            for k, (lf, started) in enumerate(in_flight):       # keep every long one going
                if lf.done():
                    code = lf.result().error_code.val
                    long_codes[code] = long_codes.get(code, 0) + 1
                    in_flight[k] = (ik.call_async(request(args.long_timeout, 2)),
                                    time.monotonic())
            spin_for(node, args.gap)
        still = sum(1 for lf, _ in in_flight if not lf.done())
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        code = under_test.stop(timeout=30)
    t = np.array([s[0] for s in short]) * 1e3
    ok = sum(1 for s in short if s[1] == 1)
    within = sum(1 for s in short if s[1] == 1 and s[0] <= 0.25)
    o = np.array([s[0] for s in others]) * 1e3
    print(f'| robot | long searches in flight | ordinary requests | SUCCESS | SUCCESS within '
          f'0.25 s | round trip median / max | FK + get_parameters answered | their max |\n'
          f'|---|---|---|---|---|---|---|---|\n'
          f'| {args.robot} | {args.long} x {args.long_timeout:g} s (manipulability; '
          f'{still} still running at the end) | {len(short)} x 0.05 s | {ok} | {within} | '
          f'{np.median(t):.1f} / {t.max():.1f} ms | {sum(1 for s in others if s[1])} of '
          f'{len(others)} | {o.max():.1f} ms |')
    print(f'\nlong searches answered meanwhile (codes): {long_codes}; node exit status {code}')


if __name__ == '__main__':
    main()
