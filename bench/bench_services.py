"""The node's IK and FK services' round trips, beside a server that does no work (issue 30).

One node (UR5e) and a reference server run side by side. The reference asks the node once for
each request below and then answers every call with that same response, so the transport,
rclpy's service path and the Python client's own work are measured beside the node, call
by call (alternating ABBA):

- ``~/moveit/compute_ik`` (GetPositionIK) as MoveIt's SrvKinematicsPlugin sends it (the
  whole robot state, ``avoid_collisions``, no timeout), a reachable target; the UR5e's
  closed form answers;
- ``~/moveit/compute_fk`` (GetPositionFK), every link of the chain;
- ``~/compute_fk`` (ComputeFK) with ``jacobian`` true, the end frame.

Per service: the node's median and p95, the reference's, and the median of the node's extra
time over the reference call next to it. Calls are spun with spin_once
(``common.call_service``), not rclpy's spin_until_future_complete, which slows every later
call of the process.

Usage (a sourced workspace, as ``./dev bench services``): python bench/bench_services.py
[--calls 200]
"""

import argparse
import os
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from common import call_service  # noqa: E402
from dh_kinematics import kinematics as kin  # noqa: E402
from dh_kinematics.robot_yaml import load_robot  # noqa: E402

NODE = '/dh_kinematics'
REFERENCE = '/bench_services_reference'
Q = np.array([0.3, -1.1, 1.4, -0.2, 0.9, -2.5])
SEED = np.array([0.2, -1.0, 1.3, -0.3, 0.8, -2.4])


def requests():
    """Return {service suffix: (type, request)} of the three calls."""
    from dh_kinematics_interfaces.srv import ComputeFK
    from geometry_msgs.msg import PoseStamped
    from moveit_msgs.srv import GetPositionFK, GetPositionIK
    from dh_kinematics.ros.conversions import pose_from_matrix
    robot = load_robot('ur5e')
    ik = GetPositionIK.Request()
    r = ik.ik_request
    r.group_name = robot.name
    r.robot_state.joint_state.name = list(robot.joint_names) + ['gripper_finger_joint']
    r.robot_state.joint_state.position = [float(v) for v in SEED] + [0.01]
    r.pose_stamped = PoseStamped(pose=pose_from_matrix(kin.end_pose(robot, Q)))
    r.pose_stamped.header.frame_id = robot.base_frame
    r.ik_link_name, r.avoid_collisions = robot.frame_names[-1], True
    fk = GetPositionFK.Request()
    fk.header.frame_id = robot.base_frame
    fk.fk_link_names = list(robot.frame_names[1:])
    fk.robot_state.joint_state.name = list(robot.joint_names)
    fk.robot_state.joint_state.position = [float(v) for v in Q]
    jac = ComputeFK.Request()
    jac.robot_state.name = list(robot.joint_names)
    jac.robot_state.position = [float(v) for v in Q]
    jac.fk_link_names, jac.jacobian = [robot.frame_names[-1]], True
    return {'moveit/compute_ik': (GetPositionIK, ik), 'moveit/compute_fk': (GetPositionFK, fk),
            'compute_fk': (ComputeFK, jac)}


def _call(node, client, req):
    """Return (ms, response) of one call."""
    t = time.perf_counter()
    res = call_service(node, client, req)
    return (time.perf_counter() - t) * 1e3, res


def serve_reference():
    """Ask the node once per request, then serve those responses under REFERENCE."""
    import rclpy
    rclpy.init()
    node = rclpy.create_node('bench_services_reference')
    answers = {}
    for name, (srv, req) in requests().items():
        client = node.create_client(srv, f'{NODE}/{name}')
        assert client.wait_for_service(timeout_sec=60), name
        answers[name] = _call(node, client, req)[1]
        node.destroy_client(client)
        node.create_service(srv, f'{REFERENCE}/{name}',
                            lambda request, response, res=answers[name]: res)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


def main(argv=None):
    """Print the table (markdown)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--calls', type=int, default=200, help='pairs of calls per service')
    ap.add_argument('--serve-reference', action='store_true', help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.serve_reference:
        return serve_reference()
    import rclpy
    from common import NodeUnderTest, paired_round_trips, stop_all
    rclpy.init()
    node = rclpy.create_node('bench_services_client')
    under_test = NodeUnderTest('ur5e')
    ref = None
    print(f'| service (UR5e; {args.calls} pairs of calls, ABBA) | node median | node p95 | '
          'reference median | reference p95 | node - reference, median |')
    print('|---|---|---|---|---|---|')
    try:
        for name, (srv, req) in requests().items():     # the node up before the reference
            c = node.create_client(srv, f'{NODE}/{name}')
            assert c.wait_for_service(timeout_sec=60), name
            node.destroy_client(c)
        ref = subprocess.Popen([sys.executable, os.path.abspath(__file__), '--serve-reference'])
        for name, (srv, req) in requests().items():
            clients = [node.create_client(srv, f'{base}/{name}') for base in (NODE, REFERENCE)]
            for c in clients:
                assert c.wait_for_service(timeout_sec=60), c.srv_name
                for _ in range(3):                      # warm-up
                    _, res = _call(node, c, req)
            code = getattr(res, 'error_code', None)
            assert code is None or code.val == 1, code
            ours, theirs, _ = paired_round_trips(node, clients, req, args.calls)
            for c in clients:
                node.destroy_client(c)
            print(f'| `{name}` ({srv.__name__}) | {np.median(ours):.2f} ms | '
                  f'{np.percentile(ours, 95):.2f} ms | {np.median(theirs):.2f} ms | '
                  f'{np.percentile(theirs, 95):.2f} ms | {np.median(ours - theirs):+.2f} ms |',
                  flush=True)
    finally:
        stop_all(node, under_test, ref)


if __name__ == '__main__':
    main()
