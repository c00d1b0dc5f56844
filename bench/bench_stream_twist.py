"""The stream's cost per joint state with and without the end frame's twist (issue 30).

The node's own handler (``Streamer.on_batch``: merge, one compiled stream_values call, the
pre-serialized messages, the publishes) for one JointState, with publishers that only take
the bytes (the middleware's send is the same for both and not measured here): a message
with positions only, and one with velocities too (which adds ``~/end_effector_twist``).
Runs alternate in one process; the table gives the best of each and the ratio.

Then the node itself (a process) at ``--rate`` JointStates a second from this process, in
paired blocks of ``--block`` seconds, ABBA: positions only (A) and positions with velocities
(B), one node process per case, so that both halves of a pair see the same machine. /tf is
subscribed in every case (a stack always reads it); besides it: nothing (B reads the
velocities, computes and sends nothing more); the twist (never spun: the node pays its sends
all the same); the twist, the poses and the end frame's pose (a stack that uses them). Each
block's CPU (ns, from /proc schedstat) of the whole node and of its stream thread alone
(``dh_stream``: take, merge, compute, serialize, the middleware's synchronous sends); the
table gives the median of the pairs' ratios B / A and their interquartile range.

Usage: python bench/bench_stream_twist.py [--robot ur5e] [--runs 7] [--messages 5000]
       [--pairs 20] [--block 0.5] [--rate 1000]
"""

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


class _Sink:
    """A publisher that keeps nothing (and has one subscriber)."""

    def publish(self, msg):
        """Take the message."""

    def get_subscription_count(self):
        """Return one: the twist is computed and written."""
        return 1


class _Log:
    """A logger that prints nothing."""

    def warning(self, *a, **k):
        """Drop the line."""

    error = warning


def _streamer(robot):
    from rclpy.clock import Clock
    from dh_kinematics.ros import params
    from dh_kinematics.ros.robot_state import build_state
    from dh_kinematics.ros.stream import Streamer
    config = params.defaults(robot_config=robot)
    state = build_state(config, lambda msg: None)
    return Streamer(state, config, (_Sink(), _Sink(), _Sink(), _Sink()), _Log(), Clock(),
                    lambda: True), state


def _messages(state, count, velocities):
    from sensor_msgs.msg import JointState
    robot = state.robot
    rng = np.random.default_rng(0)
    out = []
    for k in range(count):
        q = rng.uniform(np.maximum(robot.lower, -3), np.minimum(robot.upper, 3))
        js = JointState(name=list(robot.joint_names), position=q.tolist(),
                        velocity=rng.uniform(-1, 1, robot.n).tolist() if velocities else [])
        js.header.stamp.sec, js.header.stamp.nanosec = 1000 + k, 0
        out.append(js)
    return out


def main(argv=None):
    """Print the per-message cost table (markdown)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--robot', default='ur5e')
    ap.add_argument('--runs', type=int, default=7)
    ap.add_argument('--messages', type=int, default=5000)
    ap.add_argument('--pairs', type=int, default=20, help='ABBA pairs of blocks per case '
                    '(0: no node runs)')
    ap.add_argument('--block', type=float, default=0.5, help='seconds a block')
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--serve-reference', action='store_true', help=argparse.SUPPRESS)
    args, _ = ap.parse_known_args(argv)        # NodeUnderTest appends --ros-args ...
    if args.serve_reference:
        return serve_reference(args.robot)
    best = {}
    for run in range(args.runs):
        for with_twist in (False, True):
            streamer, state = _streamer(args.robot)
            msgs = _messages(state, args.messages, with_twist)
            t = time.perf_counter()
            for m in msgs:
                streamer.on_batch([(m, {})])
            dt = (time.perf_counter() - t) / len(msgs)
            best[with_twist] = min(best.get(with_twist, np.inf), dt)
    a, b = best[False], best[True]
    print(f'| {args.robot}, per joint state (best of {args.runs} x {args.messages}) | '
          'positions only | with velocities (+ twist) | ratio |')
    print('|---|---|---|---|')
    print(f'| Streamer.on_batch | {a * 1e6:.1f} us | {b * 1e6:.1f} us | {b / a:.3f}x |')
    if args.pairs:
        node_cpu(args)


def _blocks(pub, robot, rate, block, kinds, pid, thread):
    """Return the (process, thread) CPU seconds of each block of JointStates published.

    At ``rate``, one block of ``block`` s per entry of ``kinds`` (True: with velocities).
    """
    from sensor_msgs.msg import JointState
    from common import thread_cpu_seconds
    from dh_kinematics.demo_motion import demo_trajectory
    period, per_block = 1.0 / rate, int(round(rate * block))
    names = list(robot.joint_names)
    out = []
    t_start, k = time.perf_counter(), 0
    for with_velocity in kinds:
        c0, t0 = thread_cpu_seconds(pid), thread_cpu_seconds(pid, thread)
        for _ in range(per_block):
            delay = t_start + k * period - time.perf_counter()
            if delay > 0:
                time.sleep(delay)   # no busy wait: the node needs the cores
            t = k * period
            js = JointState(name=names, position=[float(v) for v in demo_trajectory(robot, t)])
            if with_velocity:
                js.velocity = [float(v) for v in np.cos(t) * 0.3 * np.ones(robot.n)]
            js.header.stamp.sec, js.header.stamp.nanosec = divmod(time.time_ns(), 10**9)
            pub.publish(js)
            k += 1
        out.append((thread_cpu_seconds(pid) - c0, thread_cpu_seconds(pid, thread) - t0))
    return out


def serve_reference(robot_name):
    """Answer each JointState as the node's stream does, without kinematics: the reference.

    A process that takes each joint state and sends pre-serialized messages of the node's
    sizes on the node's topics (QoS as the node's): /tf (the robot's moving frames), and
    ``~/end_effector_twist`` when the state has velocities. Its CPU with and without the twist
    is what the middleware's send of one more topic costs, whatever the node does.
    """
    import rclpy
    from geometry_msgs.msg import TransformStamped, TwistStamped
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage
    from dh_kinematics.robot_yaml import load_robot
    from dh_kinematics.ros.node import JOINT_STATE_QOS, TF_QOS
    robot = load_robot(robot_name)
    frames = robot.frame_names
    tf = TFMessage(transforms=[TransformStamped() for _ in frames[1:]])
    for t, parent, child in zip(tf.transforms, frames[:-1], frames[1:]):
        t.header.frame_id, t.child_frame_id = parent, child
    twist = TwistStamped()
    twist.header.frame_id = robot.base_frame
    tf_bytes, twist_bytes = serialize_message(tf), serialize_message(twist)
    rclpy.init()
    node = rclpy.create_node('dh_kinematics')
    pub_tf = node.create_publisher(TFMessage, '/tf', TF_QOS)
    pub_twist = node.create_publisher(TwistStamped, '~/end_effector_twist', 10)

    def on_state(msg):
        pub_tf.publish(tf_bytes)
        if len(msg.velocity):
            pub_twist.publish(twist_bytes)
    node.create_subscription(JointState, 'joint_states', on_state, JOINT_STATE_QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


def node_cpu(args):
    """Print the node's CPU ratio, velocities (the twist) over positions only, per case."""
    import rclpy
    from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage
    from common import NodeUnderTest
    from dh_kinematics.robot_yaml import load_robot
    from dh_kinematics.ros.stream import THREAD_NAME
    robot = load_robot(args.robot)
    cases = (('/tf subscribed, no twist subscriber', ('/tf',)),
             ('/tf and the twist subscribed', ('/tf', 'end_effector_twist')),
             ('/tf, the twist, poses and end_effector_pose subscribed',
              ('/tf', 'end_effector_twist', 'poses', 'end_effector_pose')))
    types = {'poses': PoseArray, 'end_effector_pose': PoseStamped,
             'end_effector_twist': TwistStamped, '/tf': TFMessage}
    rclpy.init()
    node = rclpy.create_node('bench_stream_twist')
    print(f'\n| the node at {args.rate:.0f} Hz ({args.robot}; {args.pairs} ABBA pairs of '
          f'{args.block:g} s blocks), velocities / positions only | whole node: median ratio '
          '(IQR) | per message, A -> B | stream thread: median ratio (IQR) | per message, '
          'A -> B |')
    print('|---|---|---|---|---|')
    reference = [sys.executable, os.path.abspath(__file__), '--serve-reference', '--robot',
                 args.robot]
    runs = [(case, topics, None) for case, topics in cases] + \
        [('reference (no kinematics: takes the state, sends /tf and the twist pre-serialized), '
          '/tf and the twist subscribed', ('/tf', 'end_effector_twist'), reference)]
    try:
        for case, topics, cmd in runs:
            under = NodeUnderTest(args.robot, cmd=cmd)
            pub = node.create_publisher(JointState, 'joint_states', 1000)
            subs = [node.create_subscription(
                types[t], t if t.startswith('/') else f'/dh_kinematics/{t}', lambda m: None,
                10) for t in topics]
            try:
                deadline = time.monotonic() + 60
                while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                    time.sleep(0.05)
                _blocks(pub, robot, args.rate, 2.0, (True, False), under.pid, THREAD_NAME)
                abba = (False, True, True, False)
                kinds = [with_v for _ in range(args.pairs) for with_v in abba]
                cpu = np.array(_blocks(pub, robot, args.rate, args.block, kinds, under.pid,
                                       THREAD_NAME if cmd is None else 'python'))
                quads = cpu.reshape(args.pairs, 4, 2)
                a = quads[:, [0, 3]].sum(axis=1)                       # (pairs, 2)
                b = quads[:, [1, 2]].sum(axis=1)
                ratio = b / a
                per = 1e6 / (2 * args.block * args.rate)             # us a message
                cells = [case]
                for col in (0, 1):
                    q1, med, q3 = np.percentile(ratio[:, col], [25, 50, 75])
                    cells += [f'{med:.3f}x ({q1:.3f}-{q3:.3f})',
                              f'{np.median(a[:, col]) * per:.0f} -> '
                              f'{np.median(b[:, col]) * per:.0f} us']
                print('| ' + ' | '.join(cells) + ' |', flush=True)
            finally:
                for sub in subs:
                    node.destroy_subscription(sub)
                node.destroy_publisher(pub)
                under.stop(timeout=20)
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == '__main__':
    main()
