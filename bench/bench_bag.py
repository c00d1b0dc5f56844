"""Throughput of ``dh-kinematics bag``: a recorded 1 kHz joint-state stream -> the node's outputs.

Writes a synthetic bag (``--seconds`` of 1 kHz joint states of one robot, a random walk, the
stamps the recording times), converts it (the timed part: read, merge, batch FK, serialize,
write) and reports joint states per second and the time a 1 kHz hour (3.6 M) would take at
that rate. Both storages by default.
"""

import argparse
import os
import shutil
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from dh_kinematics.bag import convert_bag  # noqa: E402
from dh_kinematics.robot_yaml import load_robot  # noqa: E402

HOUR = 3_600_000


def write_input(path, robot, n, storage):
    """Write n joint states at 1 kHz: CDR from rosbags' serializer, written with its writer."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    rng = np.random.default_rng(0)
    q = np.zeros(robot.n)
    t0 = 1_700_000_000 * 10**9
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as w:
        c = w.add_connection('/joint_states', 'sensor_msgs/msg/JointState', typestore=ts)
        for k in range(n):
            t = t0 + k * 1_000_000
            q = np.clip(q + rng.normal(0, 0.002, robot.n), robot.lower, robot.upper)
            msg = T['sensor_msgs/msg/JointState'](
                header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
                    sec=t // 10**9, nanosec=t % 10**9), frame_id=''),
                name=robot.joint_names, position=q, velocity=np.zeros(robot.n),
                effort=np.zeros(robot.n))
            w.write(c, t, ts.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=300, help='of 1 kHz input (default 300)')
    ap.add_argument('--robot', default='ur5e')
    ap.add_argument('--storage', nargs='+', default=['mcap', 'sqlite3'])
    args = ap.parse_args(argv)
    robot = load_robot(args.robot)
    n = int(args.seconds * 1000)
    print('| robot | storage | joint states | convert | per joint state | joint states / s | '
          '1 kHz hour (3.6 M) at that rate |')
    print('|---|---|---|---|---|---|---|')
    for storage in args.storage:
        tmp = tempfile.mkdtemp(prefix='bench_bag_')
        try:
            write_input(os.path.join(tmp, 'in'), robot, n, storage)
            t0 = time.perf_counter()
            s = convert_bag(os.path.join(tmp, 'in'), os.path.join(tmp, 'out'), robot)
            dt = time.perf_counter() - t0
            assert s.complete == n, s.lines()
            print(f'| {robot.name} | {storage} | {n:,} | {dt:.1f} s | {dt / n * 1e6:.1f} us | '
                  f'{n / dt:,.0f} | {HOUR * dt / n:.0f} s |', flush=True)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == '__main__':
    main()
