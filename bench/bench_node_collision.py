"""avoid_collisions through the node (issue 39): IK round trips, and the stream under objects.

One node runs example-robot-data's UR5 URDF (collision meshes) with an SRDF, a table 5 mm
under its base in the world:

* ``~/moveit/compute_ik`` round trips with ``avoid_collisions`` true and false, alternating
  (ABBA), targets whose preferred branch is free (one check) and targets whose every branch
  collides (all checked);
* the stream at ``--rate`` JointStates a second (the node's CPU a message, /tf received, its
  latency), in rounds alternating without and with a publisher sending ``--objects-hz``
  CollisionObject MOVE messages (a box swept round the arm). The sweeper is a process of its
  own: a thread beside the /tf probe would hold the probe's GIL and delay its receive times.

    python bench/bench_node_collision.py [--seconds 5] [--rounds 3] [--pairs 200]
        [--stream-priority 50]
"""

import argparse
from importlib.metadata import distribution
import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from common import (call_service, cpu_seconds, freeze_gc, NodeUnderTest, run_rate,  # noqa: E402
                    TfLatencyProbe)

ERD = str(distribution('example-robot-data').locate_file(
    'cmeel.prefix/share/example-robot-data/robots'))
UR5 = os.path.join(ERD, 'ur_description', 'urdf', 'ur5_robot.urdf')
SRDF = os.path.join(ERD, 'ur_description', 'srdf', 'ur5.srdf')


def box(op, oid, xyz, size):
    """Return a CollisionObject of one box at xyz in the root link ('world')."""
    from moveit_msgs.msg import CollisionObject
    from shape_msgs.msg import SolidPrimitive
    from geometry_msgs.msg import Pose
    m = CollisionObject(id=oid, operation=op)
    m.header.frame_id = 'world'
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in xyz)
    m.pose.orientation.w = 1.0
    if size is not None:
        m.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=list(size))]
        m.primitive_poses = [Pose()]
        m.primitive_poses[0].orientation.w = 1.0
    return m


def sweeper(hz):
    """Publish a box swept round the arm, ADD then MOVE at ``hz``, until interrupted."""
    import rclpy
    from moveit_msgs.msg import CollisionObject
    rclpy.init()
    node = rclpy.create_node('bench_node_collision_sweeper')
    pub = node.create_publisher(CollisionObject, 'collision_object', 10)
    while pub.get_subscription_count() == 0:
        time.sleep(0.05)
    k, t0 = 0, time.perf_counter()
    try:
        while True:
            a = 2 * np.pi * k / 200
            pub.publish(box(CollisionObject.ADD if k == 0 else CollisionObject.MOVE, 'sweeper',
                            (0.6 * np.cos(a), 0.6 * np.sin(a), 0.4),
                            (0.1, 0.1, 0.1) if k == 0 else None))
            k += 1
            time.sleep(max(0.0, t0 + k / hz - time.perf_counter()))
    except KeyboardInterrupt:
        pass


def ik_targets(robot, scene, k):
    """Return ({label: [(T, seed)]}) of targets with the preferred branch free / all hit."""
    from dh_kinematics import kinematics as kin
    from dh_kinematics.ik import solve_ik
    rng = np.random.default_rng(39)
    out = {'preferred branch free': [], 'every branch collides': []}
    while min(len(v) for v in out.values()) < k:
        q = rng.uniform(np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi))
        T = kin.end_pose(robot, q)
        res = solve_ik(robot, T, seed=q, collision=scene)
        if res.success and np.allclose(res.q, q):
            out['preferred branch free'].append((T, q))
        elif not res.success and solve_ik(robot, T, seed=q).success:
            out['every branch collides'].append((T, q))
    return {key: v[:k] for key, v in out.items()}


def ik_request(robot, T, seed, avoid):
    """Return a GetPositionIK request as MoveIt's plugin fills it."""
    from geometry_msgs.msg import PoseStamped
    from moveit_msgs.srv import GetPositionIK
    from dh_kinematics.ros.conversions import pose_from_matrix
    req = GetPositionIK.Request()
    r = req.ik_request
    r.group_name = robot.name
    r.robot_state.joint_state.name = list(robot.joint_names)
    r.robot_state.joint_state.position = [float(v) for v in seed]
    r.pose_stamped = PoseStamped(pose=pose_from_matrix(T))
    r.pose_stamped.header.frame_id = robot.base_frame
    r.ik_link_name = robot.frame_names[-1]
    r.avoid_collisions = avoid
    return req


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=5.0)
    ap.add_argument('--rounds', type=int, default=3)
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--objects-hz', type=float, default=100.0)
    ap.add_argument('--pairs', type=int, default=200)
    ap.add_argument('--stream-priority', type=int, default=0,
                    help="the node's stream_priority (1-99: SCHED_FIFO)")
    ap.add_argument('--sweeper', type=float, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.sweeper:
        return sweeper(args.sweeper)
    import rclpy
    import yaml
    from moveit_msgs.msg import CollisionObject
    from moveit_msgs.srv import GetPositionIK
    from sensor_msgs.msg import JointState
    from dh_kinematics.collision import collision_scene, make_shape, WorldObject
    from dh_kinematics.description import load_description
    srdf = open(SRDF).read().replace(
        '</robot>', '<disable_collisions link1="wrist_3_link" link2="ee_link" '
        'reason="Adjacent"/></robot>')
    params = os.path.join(tempfile.mkdtemp(), 'params.yaml')
    with open(params, 'w') as f:
        yaml.safe_dump({'/**': {'ros__parameters': {
            'robot_config': UR5, 'tip_link': 'tool0', 'robot_description_semantic': srdf,
            'stream_priority': args.stream_priority}}}, f)
    rclpy.init()
    node = rclpy.create_node('bench_node_collision')
    under_test = NodeUnderTest(None, args=['--ros-args', '--params-file', params])
    d = load_description(UR5, tip_link='tool0')
    robot = d.robot
    scene = collision_scene(d, srdf, urdf_path=UR5)
    T_table = np.eye(4)
    T_table[2, 3] = -0.055
    scene.add(WorldObject('table', T_table, (make_shape('box', (3.0, 3.0, 0.1)),)))
    objects = node.create_publisher(CollisionObject, 'collision_object', 10)
    ik = node.create_client(GetPositionIK, '/dh_kinematics/moveit/compute_ik')
    assert ik.wait_for_service(timeout_sec=60)
    while objects.get_subscription_count() == 0:
        time.sleep(0.05)
    objects.publish(box(CollisionObject.ADD, 'table', (0.0, 0.0, -0.055), (3.0, 3.0, 0.1)))
    time.sleep(1.0)
    print('| compute_ik, UR5 URDF + table | avoid_collisions false | true | ratio (median) |')
    print('|---|---|---|---|')
    for label, items in ik_targets(robot, scene, 20).items():
        times = {False: [], True: []}
        for k in range(args.pairs):
            T, q = items[k % len(items)]
            for avoid in ((False, True) if k % 2 == 0 else (True, False)):
                t = time.perf_counter()
                call_service(node, ik, ik_request(robot, T, q, avoid))
                times[avoid].append((time.perf_counter() - t) * 1e3)
        a, b = np.median(times[False]), np.median(times[True])
        print(f'| {label} | {a:.2f} ms | {b:.2f} ms | {b / a:.2f}x |')
    # the stream, without and with objects arriving
    freeze_gc()
    probe = TfLatencyProbe()
    pub = node.create_publisher(JointState, 'joint_states', 1000)
    while pub.get_subscription_count() == 0:
        time.sleep(0.05)
    rows = {False: [], True: []}
    for r in range(args.rounds):
        for with_objects in ((False, True) if r % 2 == 0 else (True, False)):
            sweep = subprocess.Popen([sys.executable, __file__, '--sweeper',
                                      str(args.objects_hz)]) if with_objects else None
            if sweep:
                time.sleep(2.0)                     # its node found, the ADD taken
            c0 = cpu_seconds(under_test.pid)
            st = run_rate(pub, robot, args.rate, args.seconds, probe)
            cpu = cpu_seconds(under_test.pid) - c0
            if sweep:
                sweep.send_signal(signal.SIGINT)
                sweep.wait(20)
            rows[with_objects].append((cpu / st['sent'] * 1e6, st['received'] / st['sent'],
                                       st['p50_us'], st['p99_us']))
    print(f'\n| stream at {args.rate:g} Hz | CPU a message | /tf received | p50 | p99 |')
    print('|---|---|---|---|---|')
    for with_objects, label in ((False, 'no objects'),
                                (True, f'{args.objects_hz:g} Hz CollisionObject MOVE')):
        v = np.median(np.array(rows[with_objects]), axis=0)
        print(f'| {label} | {v[0]:.0f} us | {100 * v[1]:.1f} % | {v[2]:.0f} us | '
              f'{v[3]:.0f} us |')
    ratio = np.median([b[0] / a[0] for a, b in zip(rows[False], rows[True])])
    print(f'\nCPU a message with objects arriving / without (median of rounds): {ratio:.3f}x')
    probe.close()
    under_test.stop()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    main()
