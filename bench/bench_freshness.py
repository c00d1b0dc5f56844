"""Freshness under overload: /tf age at 1x, 2x and 4x the joint-state rate the node sustains.

The node (iiwa14, as bench_node.py) runs as a child process pinned to one core, beside a
process that keeps that core busy (``--contend``, default on): a node with half a core, as on
a slow day. This process publishes JointState (stamp = send time) from the other core and
receives /tf raw. First the sustained rate R is found (the highest of ``--rates`` with
nothing skipped or dropped and p99 age < 50 ms); then R, 2R and 4R run for ``--seconds``
each, with a fresh node each, and the table reports the age of every /tf received (receive
time - stamp of the joint state it carries; the publisher sends continuously, so this bounds
the age relative to the newest joint state) and the node's own accounting.
Goal (issue 13): p99 age < 50 ms at every multiple, nothing skipped at 1x.

    python bench/bench_freshness.py --seconds 20
"""

import argparse
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from common import freeze_gc, NodeUnderTest, run_rate, TfLatencyProbe  # noqa: E402

COUNTS = re.compile(r'(\d+) joint_states messages taken, (\d+) outputs published, (?:(\d+) '
                    r'skipped for fresher ones, )?(\d+) dropped')   # (builds before 13: none)


def run(robot, rate, seconds, contend, cmd=None):
    """One node, one rate: return (stats, taken, published, skipped, dropped)."""
    import rclpy
    from sensor_msgs.msg import JointState
    prefix = ['taskset', '-c', '1'] if contend else []
    hog = subprocess.Popen(prefix + [sys.executable, '-c', 'while True: pass']) if contend \
        else None
    under_test = NodeUnderTest(robot.name, prefix=prefix, cmd=cmd)
    node = rclpy.create_node('bench_freshness')
    probe = TfLatencyProbe('bench_freshness_probe')
    pub = node.create_publisher(JointState, 'joint_states', 1000)
    try:
        deadline = time.monotonic() + 60
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(2.0)
        run_rate(pub, robot, 200, 1.0, probe)       # warm-up
        freeze_gc()
        stats = run_rate(pub, robot, rate, seconds, probe)
    finally:
        probe.close()
        node.destroy_node()
        under_test.stop(timeout=30)
        if hog is not None:
            hog.kill()
            hog.wait()
    m = COUNTS.search(under_test.counts())
    counts = tuple(int(v or 0) for v in m.groups()) if m else (-1,) * 4
    return (stats,) + counts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--robot', default='iiwa14')
    ap.add_argument('--seconds', type=float, default=20.0)
    ap.add_argument('--rates', type=float, nargs='+',
                    default=[250, 500, 750, 1000, 1500, 2000, 3000, 4000])
    ap.add_argument('--sustained', type=float, help='skip the search: R in Hz')
    ap.add_argument('--no-contend', dest='contend', action='store_false')
    ap.add_argument('--node-cmd', help='a shell command that runs another build of the node '
                    '(for a comparison in the same run); ROS arguments are appended')
    args = ap.parse_args(argv)
    sys.setswitchinterval(1e-4)
    os.sched_setaffinity(0, {0})
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    from dh_kinematics.robot_yaml import load_robot
    robot = load_robot(args.robot)
    rclpy.init()
    head = ('| phase | rate asked (Hz) | sent | rate sent (Hz) | /tf received | age p50 | '
            'age p99 | age max | taken | published | skipped | dropped |\n'
            '|---|---|---|---|---|---|---|---|---|---|---|---|')
    print(head, flush=True)

    def row(phase, rate, seconds):
        s, taken, published, skipped, dropped = run(robot, rate, seconds, args.contend, cmd)
        print(f'| {phase} | {rate:.0f} | {s["sent"]} | {s["sent"] / s["seconds"]:.0f} | '
              f'{s["received"]} | {s["p50_us"] / 1e3:.1f} ms | {s["p99_us"] / 1e3:.1f} ms | '
              f'{s["max_us"] / 1e3:.1f} ms | {taken} | {published} | {skipped} | {dropped} |',
              flush=True)
        return s, skipped, dropped
    cmd = ['bash', '-c', args.node_cmd + ' "$@"', 'node'] if args.node_cmd else None
    R = args.sustained
    if R is None:
        for rate in args.rates:
            s, skipped, dropped = row('search', rate, min(args.seconds, 10.0))
            if skipped or dropped or s['p99_us'] > 50_000:
                break
            R = rate
        if R is None:
            print('\nno rate sustained')
            return 1
    print(f'\nsustained rate R = {R:.0f} Hz', flush=True)
    for k in (1, 2, 4):
        row(f'{k}x R', k * R, args.seconds)
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
