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

Last, where the twist's cost goes, in the node's own context: the node's four publishers
(its QoS) in this process, a reader of /tf and the twist spinning in another, and three
Streamers fed the same trajectory at ``--rate`` in interleaved blocks: positions only; with
velocities, the twist's publisher a sink that reports one subscriber (the node's own work:
the velocities read, J q_dot, the bytes); with velocities and the real publisher (the same
plus the middleware's send). Thread CPU of each ``on_batch`` (which sends /tf too); the table
gives the medians of the rounds' differences against positions only. A profiler attached to
the stream thread is no substitute: ``perf record -g -t`` on it adds ~50 us a message and
hid the twist's whole cost in one such run.

Usage: python bench/bench_stream_twist.py [--robot ur5e] [--runs 7] [--messages 5000]
       [--pairs 20] [--block 0.5] [--rate 1000] [--rounds 20]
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


def _streamer(robot, publishers=None):
    """Return (a Streamer of ``robot``, its state); ``publishers`` None: four sinks."""
    from rclpy.clock import Clock
    from dh_kinematics.ros import params
    from dh_kinematics.ros.robot_state import build_state
    from dh_kinematics.ros.stream import Streamer
    config = params.defaults(robot_config=robot)
    state = build_state(config, lambda msg: None)
    publishers = publishers or (_Sink(), _Sink(), _Sink(), _Sink())
    return Streamer(state, config, publishers, _Log(), Clock(), lambda: True), state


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
    ap.add_argument('--rounds', type=int, default=20, help='rounds of the in-context '
                    'decomposition (0: none)')
    ap.add_argument('--serve-reference', action='store_true', help=argparse.SUPPRESS)
    ap.add_argument('--serve-reader', action='store_true', help=argparse.SUPPRESS)
    args, _ = ap.parse_known_args(argv)        # NodeUnderTest appends --ros-args ...
    if args.serve_reference:
        return serve_reference(args.robot)
    if args.serve_reader:
        return serve_reader()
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
    per_message = node_cpu(args) if args.pairs else None
    if args.rounds:
        in_context(args, per_message)


class _Paced:
    """JointStates of the demo trajectory at ``rate`` a second, each handed out on its time."""

    def __init__(self, robot, rate):
        self.robot, self.names, self.period = robot, list(robot.joint_names), 1.0 / rate
        self.k, self.t_start = 0, time.perf_counter()

    def states(self, count, with_velocity):
        """Yield the next ``count`` JointStates, with velocities or without, stamped now."""
        from sensor_msgs.msg import JointState
        from dh_kinematics.demo_motion import demo_trajectory
        robot = self.robot
        for _ in range(count):
            t = self.k * self.period
            delay = self.t_start + t - time.perf_counter()
            if delay > 0:
                time.sleep(delay)   # no busy wait: the node needs the cores
            js = JointState(name=self.names,
                            position=[float(v) for v in demo_trajectory(robot, t)])
            if with_velocity:
                js.velocity = [float(v) for v in np.cos(t) * 0.3 * np.ones(robot.n)]
            js.header.stamp.sec, js.header.stamp.nanosec = divmod(time.time_ns(), 10**9)
            yield js
            self.k += 1


def _blocks(pub, robot, rate, block, kinds, pid, thread):
    """Return the (process, thread) CPU seconds of each block of JointStates published.

    At ``rate``, one block of ``block`` s per entry of ``kinds`` (True: with velocities).
    """
    from common import thread_cpu_seconds
    paced, per_block = _Paced(robot, rate), int(round(rate * block))
    out = []
    for with_velocity in kinds:
        c0, t0 = thread_cpu_seconds(pid), thread_cpu_seconds(pid, thread)
        for js in paced.states(per_block, with_velocity):
            pub.publish(js)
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


TWIST_CASE = '/tf and the twist subscribed'


def node_cpu(args):
    """Print the node's CPU ratio, velocities (the twist) over positions only, per case.

    Return the whole node's CPU per message (us) with positions only in :data:`TWIST_CASE`.
    """
    import rclpy
    from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage
    from common import NodeUnderTest
    from dh_kinematics.robot_yaml import load_robot
    from dh_kinematics.ros.stream import THREAD_NAME
    robot = load_robot(args.robot)
    cases = (('/tf subscribed, no twist subscriber', ('/tf',)),
             (TWIST_CASE, ('/tf', 'end_effector_twist')),
             ('/tf, the twist, poses and end_effector_pose subscribed',
              ('/tf', 'end_effector_twist', 'poses', 'end_effector_pose')))
    types = {'poses': PoseArray, 'end_effector_pose': PoseStamped,
             'end_effector_twist': TwistStamped, '/tf': TFMessage}
    rclpy.init()
    node = rclpy.create_node('bench_stream_twist')
    per_message = None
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
                if case == TWIST_CASE:
                    per_message = np.median(a[:, 0]) * per
            finally:
                for sub in subs:
                    node.destroy_subscription(sub)
                node.destroy_publisher(pub)
                under.stop(timeout=20)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return per_message


def serve_reader():
    """Read /tf and the in-context twist (spinning), as a stack reads both."""
    import rclpy
    from geometry_msgs.msg import TwistStamped
    from tf2_msgs.msg import TFMessage
    from dh_kinematics.ros.node import TF_QOS
    rclpy.init()
    node = rclpy.create_node('bench_stream_twist_reader')
    node.create_subscription(TFMessage, '/tf', lambda m: None, TF_QOS)
    node.create_subscription(TwistStamped, CONTEXT_TOPICS[3], lambda m: None, 10)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except RuntimeError:      # a take cut short by the SIGINT that ends this process
        if rclpy.ok():
            raise


#: The in-context publishers' topics: the node's, under a namespace of the bench's own.
CONTEXT_TOPICS = ('/tf', '/bench_stream_twist/poses', '/bench_stream_twist/end_effector_pose',
                  '/bench_stream_twist/end_effector_twist')


def in_context(args, per_message=None):
    """Print the twist's own work and its send, in the node's context (module docstring).

    ``per_message``: the whole node's CPU per message (us), for the shares.
    """
    import rclpy
    from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
    from tf2_msgs.msg import TFMessage
    from common import NodeUnderTest
    from dh_kinematics.robot_yaml import load_robot
    from dh_kinematics.ros.node import TF_QOS
    rclpy.init()
    node = rclpy.create_node('bench_stream_twist_context')
    types = (TFMessage, PoseArray, PoseStamped, TwistStamped)
    qos = (TF_QOS, 10, 10, 10)
    pubs = [node.create_publisher(t, name, q) for t, name, q in zip(types, CONTEXT_TOPICS, qos)]
    reader = NodeUnderTest(args.robot, cmd=[sys.executable, os.path.abspath(__file__),
                                            '--serve-reader'])
    try:
        deadline = time.monotonic() + 60
        while min(pubs[0].get_subscription_count(), pubs[3].get_subscription_count()) == 0:
            if time.monotonic() > deadline:
                raise RuntimeError('the reader process did not subscribe within 60 s')
            time.sleep(0.05)
        # (with velocities, publishers) of each variant; each Streamer has a state of its own
        variants = ((False, pubs), (True, pubs[:3] + [_Sink()]), (True, pubs))
        streamers = [_streamer(args.robot, p)[0] for _, p in variants]
        paced, n = _Paced(load_robot(args.robot), args.rate), int(round(args.rate * args.block))
        cpu = np.zeros((args.rounds + 1, len(variants)))
        for r in range(args.rounds + 1):                 # round 0: warm-up
            for v, ((with_velocity, _), streamer) in enumerate(zip(variants, streamers)):
                total = 0
                for js in paced.states(n, with_velocity):
                    c = time.thread_time_ns()
                    streamer.on_batch([(js, {})])
                    total += time.thread_time_ns() - c
                cpu[r, v] = total / n * 1e-3                     # us a message
        cpu = cpu[1:]
        own, send = cpu[:, 1] - cpu[:, 0], cpu[:, 2] - cpu[:, 1]
        print(f"\n| in the node's context at {args.rate:.0f} Hz ({args.robot}; {args.rounds} "
              f'rounds of {args.block:g} s blocks; /tf and the twist read by another process) '
              "| on_batch, us a message: median (IQR) | share of the node's CPU a message |")
        print('|---|---|---|')
        q1, med, q3 = np.percentile(cpu[:, 0], [25, 50, 75])
        print(f'| positions only (merge, FK, /tf sent) | {med:.1f} ({q1:.1f}-{q3:.1f}) | |')
        for label, x in (("+ the twist's own work (velocities read, J q_dot, bytes)", own),
                         ("+ the twist's send (the middleware)", send),
                         ('the twist in all', own + send)):
            q1, med, q3 = np.percentile(x, [25, 50, 75])
            pct = f'{100 * med / per_message:.1f} % of {per_message:.0f} us' \
                if per_message else ''
            print(f'| {label} | {med:+.1f} ({q1:+.1f} to {q3:+.1f}) | {pct} |', flush=True)
    finally:
        reader.stop(timeout=20)
        node.destroy_node()
        rclpy.shutdown()


if __name__ == '__main__':
    main()
