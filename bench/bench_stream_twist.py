"""The stream's cost per joint state with and without the end frame's twist (issue 30).

The node's own handler (``Streamer.on_batch``: merge, one compiled stream_values call, the
pre-serialized messages, the publishes) for one JointState, with publishers that only take
the bytes (the middleware's send is the same for both and not measured here): a message
with positions only, and one with velocities too (which adds ``~/end_effector_twist``).
Runs alternate in one process; the table gives the best of each and the ratio.

Then the node itself (a process, started per run) at ``--rate`` JointStates a second from
this process, alternated: positions only; positions and velocities with no subscriber to the
twist (the node reads the velocities, computes and sends no twist); the same with a
subscriber (never spun: the node pays its sends all the same). Then both again with every
pose output subscribed too (``~/poses``, ``~/end_effector_pose``: a stack that uses them).
Its CPU (user + system) per second, and so per message, with the middleware's sends
included: the rows apart give the cost of the velocities and of the twist's send.

Usage: python bench/bench_stream_twist.py [--robot ur5e] [--runs 7] [--messages 5000]
       [--node-runs 3] [--rate 1000] [--seconds 10]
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
    ap.add_argument('--node-runs', type=int, default=3)
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--seconds', type=float, default=10.0)
    args = ap.parse_args(argv)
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
    if args.node_runs:
        node_cpu(args)


def node_cpu(args):
    """Print the node's CPU at ``args.rate``: positions, velocities, velocities + subscriber."""
    import statistics
    import rclpy
    from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
    from sensor_msgs.msg import JointState
    from common import cpu_seconds, NodeUnderTest, run_rate, TfLatencyProbe
    from dh_kinematics.robot_yaml import load_robot
    robot = load_robot(args.robot)
    rclpy.init()
    node = rclpy.create_node('bench_stream_twist')
    kinds = ('positions only', 'velocities, no twist subscriber', 'velocities + twist subscriber',
             'positions only, poses subscribed', 'velocities, poses + twist subscribed')
    # the topics each kind subscribes to (never spun), besides the probe's /tf
    topics = {kinds[2]: ('end_effector_twist',), kinds[3]: ('poses', 'end_effector_pose'),
              kinds[4]: ('poses', 'end_effector_pose', 'end_effector_twist')}
    types = {'poses': PoseArray, 'end_effector_pose': PoseStamped,
             'end_effector_twist': TwistStamped}
    cpu = {k: [] for k in kinds}
    try:
        for run in range(args.node_runs):
            for kind in kinds:
                under = NodeUnderTest(args.robot)
                probe = TfLatencyProbe(f'bench_twist_probe_{run}_{kinds.index(kind)}')
                pub = node.create_publisher(JointState, 'joint_states', 1000)
                subs = [node.create_subscription(types[t], f'/dh_kinematics/{t}', lambda m: None,
                                                 10) for t in topics.get(kind, ())]
                vel = (lambda t: np.cos(t) * 0.3 * np.ones(robot.n)) \
                    if kind.startswith('velocities') else None
                try:
                    deadline = time.monotonic() + 60
                    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                        time.sleep(0.05)
                    run_rate(pub, robot, 200, 1.0, probe, velocities=vel)      # warm-up
                    c0, w0 = cpu_seconds(under.pid), time.monotonic()
                    s = run_rate(pub, robot, args.rate, args.seconds, probe, velocities=vel)
                    cpu[kind].append((cpu_seconds(under.pid) - c0) / (time.monotonic() - w0))
                    assert s['received'] >= 0.95 * s['sent'], s
                finally:
                    probe.close()
                    node.destroy_publisher(pub)
                    for sub in subs:
                        node.destroy_subscription(sub)
                    under.stop(timeout=20)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    print(f'\n| the node at {args.rate:.0f} Hz ({args.robot}, {args.node_runs} alternated runs of '
          f'{args.seconds:g} s) | CPU (median) | a message | x positions only (alike '
          'subscribed) | runs |')
    print('|---|---|---|---|---|')
    for kind in kinds:
        c = statistics.median(cpu[kind])
        base = statistics.median(cpu[kinds[3] if 'poses' in kind else kinds[0]])
        print(f'| {kind} | {100 * c:.1f} % | {1e6 * c / args.rate:.0f} us | {c / base:.3f}x | '
              f'{", ".join(f"{100 * x:.1f} %" for x in cpu[kind])} |')


if __name__ == '__main__':
    main()
