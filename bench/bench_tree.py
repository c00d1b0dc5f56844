"""The whole URDF tree on /tf (issue 28): node CPU at 1 kHz, and start-up from a xacro file.

1. Node CPU at a 1 kHz JointState stream, measured from another process: Baxter's whole tree
   (57 links; its right arm as the chain for poses and IK, every other joint, both grippers'
   mimic joints, 38 fixed joints) against the chain-only UR5e, runs alternated in one process.
2. Start-up: time from starting the node to its first /tf, with Baxter as a ``.xacro``
   robot_config (expanded by xacro at load) against the same robot as its expanded ``.urdf``,
   runs alternated.

    python bench/bench_tree.py --seconds 10 --runs 3
"""

import argparse
from importlib.metadata import distribution
import os
import statistics
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from common import cpu_seconds, freeze_gc, NodeUnderTest, run_rate, TfLatencyProbe  # noqa


def _baxter():
    root = distribution('example-robot-data').locate_file(
        'cmeel.prefix/share/example-robot-data/robots')
    return str(root / 'baxter_description/urdf/baxter.urdf')


def _xacro_of(urdf_path, folder):
    """Write a xacro file that expands to the URDF (a property, a macro for its empty links)."""
    import re
    text = open(urdf_path).read()
    if 'xmlns:xacro=' not in text:
        text = text.replace('<robot ', '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" ', 1)
    body = re.sub(r'<link name="([^"]+)"\s*/>', r'<xacro:empty_link name="\1"/>', text)
    at = body.index('>', body.index('<robot ')) + 1
    body = (body[:at] + '<xacro:property name="unused" value="${pi / 2}"/>'
            '<xacro:macro name="empty_link" params="name"><link name="${name}"/></xacro:macro>'
            + body[at:])
    path = os.path.join(folder, 'baxter.urdf.xacro')
    with open(path, 'w') as f:
        f.write(body)
    return path


def cpu_at_rate(label, robot_config, extra, names, values, rate, seconds, node, pub_topic):
    """Return (CPU fraction, stats) of one node at ``rate`` for ``seconds``."""
    from sensor_msgs.msg import JointState
    under = NodeUnderTest(robot_config, extra=extra)
    probe = TfLatencyProbe(f'bench_tree_probe_{label}')
    pub = node.create_publisher(JointState, pub_topic, 1000)
    try:
        deadline = time.monotonic() + 60
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        run_rate(pub, None, 200, 1.0, probe, names, values)      # warm-up
        c0, w0 = cpu_seconds(under.pid), time.monotonic()
        s = run_rate(pub, None, rate, seconds, probe, names, values)
        cpu = (cpu_seconds(under.pid) - c0) / (time.monotonic() - w0)
    finally:
        probe.close()
        node.destroy_publisher(pub)
        under.stop(timeout=20)
    return cpu, s


def first_tf(robot_config, node, names, timeout=120.0):
    """Return seconds from starting the node to its first /tf."""
    import rclpy
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage
    first = []
    sub = node.create_subscription(TFMessage, '/tf', lambda m: first or first.append(
        time.monotonic()), 10)
    pub = node.create_publisher(JointState, 'joint_states', 10)
    t0 = time.monotonic()
    under = NodeUnderTest(robot_config)
    next_pub = t0
    try:
        while not first and time.monotonic() - t0 < timeout:
            if time.monotonic() >= next_pub:
                pub.publish(JointState(name=names, position=[0.1] * len(names)))
                next_pub = time.monotonic() + 0.01
            rclpy.spin_once(node, timeout_sec=0.002)
    finally:
        under.stop()
        node.destroy_subscription(sub)
        node.destroy_publisher(pub)
    if not first:
        raise RuntimeError('no /tf: ' + ''.join(under.log[-10:]))
    return first[0] - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--seconds', type=float, default=10.0)
    ap.add_argument('--runs', type=int, default=3)
    ap.add_argument('--starts', type=int, default=5)
    args = ap.parse_args(argv)
    sys.setswitchinterval(1e-4)
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    from dh_kinematics.demo_motion import demo_trajectory
    from dh_kinematics.description import load_description
    from dh_kinematics.robot_yaml import load_robot
    baxter = _baxter()
    d = load_description(baxter, tip_link='right_gripper')
    ur5e = load_robot('ur5e')
    t = d.tree
    lo = np.maximum(t.lower, -1.0)
    hi = np.minimum(t.upper, 1.0)
    mid, amp = (lo + hi) / 2, (hi - lo) / 2

    def baxter_values(s):
        return mid + amp * np.sin(2 * np.pi * 0.2 * s + np.arange(len(mid)))

    cases = {
        'ur5e (chain only, 12 /tf rows)': ('ur5e', [], ur5e.joint_names,
                                           lambda s: demo_trajectory(ur5e, s)),
        f'baxter (whole tree: {len(t.variables)} joints, {len(t.mimic)} mimic, '
        f'{len(d.tree.moving) + d.robot.n} /tf rows, {len(t.static) + 1} static)':
            (baxter, ['-p', 'tip_link:=right_gripper'], t.variables, baxter_values),
    }
    rclpy.init()
    node = rclpy.create_node('bench_tree_client')
    freeze_gc()
    cpu = {k: [] for k in cases}
    try:
        print(f'## node CPU at {args.rate:.0f} Hz ({args.seconds:g} s a run, runs alternated)'
              '\n\n| robot | node CPU per run | median | /tf received / sent (last run) | '
              'p99 latency |\n|---|---|---|---|---|')
        last = {}
        for r in range(args.runs):
            for label in (list(cases) if r % 2 == 0 else list(cases)[::-1]):
                config, extra, names, values = cases[label]
                c, s = cpu_at_rate(f'{r}_{len(cpu[label])}', config, extra, names, values,
                                   args.rate, args.seconds, node, 'joint_states')
                cpu[label].append(c)
                last[label] = s
        for label in cases:
            s = last[label]
            print(f'| {label} | {", ".join(f"{100 * c:.0f} %" for c in cpu[label])} | '
                  f'{100 * statistics.median(cpu[label]):.0f} % | {s["received"]} / '
                  f'{s["sent"]} | {s["p99_us"]:.0f} us |')
        a, b = (statistics.median(cpu[k]) for k in cases)
        print(f'\nBaxter / UR5e node CPU: {b / a:.2f}x (goal: at most 1.5x)')
        with tempfile.TemporaryDirectory() as tmp:
            xacro_path = _xacro_of(baxter, tmp)
            from dh_kinematics.xacro_expand import expand_xacro
            expanded = os.path.join(tmp, 'baxter_expanded.urdf')
            with open(expanded, 'w') as f:
                f.write(expand_xacro(xacro_path))
            starts = {'.xacro': [], '.urdf (expanded)': []}
            for r in range(args.starts):
                for label, path in ((('.xacro', xacro_path), ('.urdf (expanded)', expanded))
                                    if r % 2 == 0 else
                                    (('.urdf (expanded)', expanded), ('.xacro', xacro_path))):
                    starts[label].append(first_tf(path, node, list(t.variables)))
            print(f'\n## start-up to the first /tf, Baxter ({args.starts} starts each, '
                  'alternated)\n\n| robot_config | median | min | max |\n|---|---|---|---|')
            for label, v in starts.items():
                print(f'| {label} | {statistics.median(v):.2f} s | {min(v):.2f} s | '
                      f'{max(v):.2f} s |')
            gap = statistics.median(starts['.xacro']) - \
                statistics.median(starts['.urdf (expanded)'])
            low = min(starts['.xacro']) - min(starts['.urdf (expanded)'])
            print(f'\nxacro costs {gap:+.2f} s at start by the medians, {low:+.2f} s by the '
                  'minima (goal: within 1 s); the first /tf also waits for discovery, which '
                  'varies from start to start')
            loads = {'.xacro': [], '.urdf (expanded)': []}
            for _ in range(20):
                for label, path in (('.xacro', xacro_path), ('.urdf (expanded)', expanded)):
                    t0 = time.perf_counter()
                    load_description(path)
                    loads[label].append(time.perf_counter() - t0)
            x, u = (1e3 * statistics.median(loads[k]) for k in loads)
            print(f'\nloading the robot in process (what the node does at start), median of 20: '
                  f'.xacro {x:.1f} ms, .urdf {u:.1f} ms: xacro adds {x - u:.1f} ms')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
