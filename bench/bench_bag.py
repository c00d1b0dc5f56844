"""Throughput of ``dh-kinematics bag``: a recorded 1 kHz joint-state stream -> the node's outputs.

Writes a synthetic bag (``--seconds`` of 1 kHz joint states of one robot, a random walk with
its velocities, the stamps the recording times; by default the 1 kHz hour itself, 3.6 M),
converts it (the timed part: read, merge, batch FK and twist, serialize, write) and reports
the time, joint states per second and the output's size. For scale on the day, the same run
also times rosbags' own reader reading the input through (nothing done with the messages). Both
storages by default.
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
from dh_kinematics.bag.write import BulkWriter  # noqa: E402
from dh_kinematics.robot_yaml import load_robot  # noqa: E402

HOUR = 3_600_000


def write_input(path, robot, n, storage):
    """Write n joint states at 1 kHz (a random walk and its velocities), recording time = stamp.

    One message is serialized by rosbags; the others are its bytes with other positions,
    velocities and stamps (where the package's JointState reader finds them), written in bulk
    (not timed).
    """
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.typesys import get_typestore, Stores
    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    msg = T['sensor_msgs/msg/JointState'](
        header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
                                        frame_id=''),
        name=robot.joint_names, position=np.arange(robot.n) + 1e300,
        velocity=np.arange(robot.n) + 2e300, effort=np.zeros(robot.n))
    raw = bytes(ts.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))
    at = raw.find((np.arange(robot.n) + 1e300).tobytes())      # the positions
    v_at = raw.find((np.arange(robot.n) + 2e300).tobytes())    # the velocities
    rng = np.random.default_rng(0)
    q = np.zeros(robot.n)
    t0 = 1_700_000_000 * 10**9
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    with BulkWriter(path, version=9, storage_plugin=plugin) as w:
        c = w.add_connection('/joint_states', 'sensor_msgs/msg/JointState', typestore=ts)
        for start in range(0, n, 50_000):
            m = min(50_000, n - start)
            walk = q + np.cumsum(rng.normal(0, 0.002, (m, robot.n)), axis=0)
            Q = np.clip(walk, robot.lower, robot.upper)
            QD = np.diff(np.vstack([q, Q]), axis=0) * 1000.0       # rad/s at 1 kHz
            q = Q[-1]
            t = t0 + (start + np.arange(m, dtype=np.int64)) * 1_000_000
            stride, (col,) = w.row_layout([len(raw)])
            rows = np.empty((m, stride), dtype=np.uint8)
            rows[:, col:col + len(raw)] = np.frombuffer(raw, np.uint8)
            stamp = np.stack([t // 10**9, t % 10**9], axis=1).astype('<u4')
            rows[:, col + 4:col + 12] = stamp.view(np.uint8)
            rows[:, col + at:col + at + 8 * robot.n] = Q.astype('<f8').view(np.uint8)
            rows[:, col + v_at:col + v_at + 8 * robot.n] = QD.astype('<f8').view(np.uint8)
            w.write_rows([c], t, rows, [len(raw)])
            w.end_block()


def read_through(path):
    """Return the seconds rosbags' reader takes to yield every message of the bag."""
    from rosbags.rosbag2 import Reader
    t0 = time.perf_counter()
    with Reader(path) as r:
        for _ in r.messages():
            pass
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=3600,
                    help='of 1 kHz input (default 3600: the 1 kHz hour itself)')
    ap.add_argument('--robot', default='ur5e')
    ap.add_argument('--storage', nargs='+', default=['mcap', 'sqlite3'])
    args = ap.parse_args(argv)
    robot = load_robot(args.robot)
    n = int(args.seconds * 1000)
    print('| robot | storage | joint states | convert | per joint state | 1 kHz hour at that rate '
          '| output | rosbags reading the input alone |')
    print('|---|---|---|---|---|---|---|---|')
    for storage in args.storage:
        tmp = tempfile.mkdtemp(prefix='bench_bag_')
        try:
            write_input(os.path.join(tmp, 'in'), robot, n, storage)
            t0 = time.perf_counter()
            s = convert_bag(os.path.join(tmp, 'in'), os.path.join(tmp, 'out'), robot)
            dt = time.perf_counter() - t0
            # + /tf, poses, end_effector_pose (and twist, where the build writes it), /tf_static
            assert s.complete == n and s.messages_out - (4 + bool(getattr(s, 'twists', 0))) * n \
                in (0, 1), s.lines()
            size = sum(os.path.getsize(os.path.join(tmp, 'out', f))
                       for f in os.listdir(os.path.join(tmp, 'out')))
            read = read_through(os.path.join(tmp, 'in'))
            print(f'| {robot.name} | {storage} | {n:,} | {dt:.1f} s | {dt / n * 1e6:.1f} us | '
                  f'{HOUR * dt / n:.0f} s | {size / 2**30:.2f} GiB | {read:.1f} s |', flush=True)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == '__main__':
    main()
