"""The bag conversion's bulk paths (issue 17) against their message-by-message counterparts.

The conversion merges runs of one publisher's joint states as arrays, writes complete states
as rows, reads indexed MCAP from its message indexes and writes on threads. Each is compared
here with the plain way of doing the same: the node's merger message by message, the
template filled message by message, rosbags' own reader. test_bag.py checks the outputs
against FK and the node.
"""

import math

import numpy as np
import pytest

from dh_kinematics.bag import BagError, convert, convert_bag, merge as bag_merge, \
    write as bag_writer
from dh_kinematics.bag.read import message_batches
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.serialized import Template

rosbags = pytest.importorskip('rosbags')
from rosbags.rosbag2 import Reader  # noqa: E402, I100
from test_bag import JS, TS, write_bag  # noqa: E402

STRING = 'std_msgs/msg/String'
T0 = 1_700_000_000 * 10**9


def joint_state(names, q, stamp_ns, frame='', rng=None, nan_velocity=False):
    """CDR of a JointState with varying velocities and efforts (none without rng)."""
    T = TS.types
    v = rng.normal(size=len(names)) if rng is not None else np.zeros(0)
    if nan_velocity:
        v[0] = math.nan
    msg = T[JS](header=T['std_msgs/msg/Header'](
        stamp=T['builtin_interfaces/msg/Time'](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9),
        frame_id=frame), name=list(names), position=np.asarray(q, dtype=float), velocity=v,
        effort=v * 2)
    return bytes(TS.serialize_cdr(msg, JS))


def recording(robot, n, seed):
    """A recorded run that leaves and re-enters runs in every way the merger cares about.

    A main publisher with varying velocities and efforts; a stretch where a second one
    (the last joint) alternates with it; a clock reset; zero stamps; a frame id change (a
    new byte layout); a NaN, an older stamp and a length mismatch inside runs; a NaN velocity
    inside a run and a stretch without velocities (no twist); another topic, some of it at
    the very times of joint states.
    """
    rng = np.random.default_rng(seed)
    names = list(robot.joint_names)
    lo, hi = np.maximum(robot.lower, -3.0), np.minimum(robot.upper, 3.0)
    q = rng.uniform(lo, hi)
    msgs, frame, back = [], '', 0
    for k in range(n):
        t = T0 + k * 1_000_000
        q = np.clip(q + rng.normal(0, 0.01, robot.n), lo, hi)
        if k == n // 2:
            back = 5 * 10**9                         # the clock restarts 5 s earlier
        if k == 3 * n // 4:
            frame = 'base'
        stamp = t - back - 250_000                   # stamped 0.25 ms before it was recorded
        if k % 97 == 13:
            msgs.append((t, '/chatter', STRING, bytes(TS.serialize_cdr(
                TS.types[STRING](data=f'at {k}'), STRING))))
        if k < 3 or n // 5 <= k < n // 5 + 40 and k % 2:   # a second publisher: first
            #                                                  alone (partial), then alternating
            msgs.append((t, '/joint_states', JS,
                         joint_state(names[-1:], q[-1:], stamp, frame, rng)))
            continue
        if n // 3 <= k < n // 3 + 10:
            stamp = 0                                # zero stamps: the recording time
        v = q.copy()
        if k == n // 3 + 50:
            v[0] = math.nan
        if k == n // 3 + 60:
            stamp -= 3_000_000                       # older than the last few accepted
        if k == n // 3 + 80:
            stamp -= 1_000_000                       # as old as the one before: accepted
        if k == n // 3 + 90:
            stamp -= 1_500_000                       # 0.5 ms older than the one before
        msgs.append((t, '/joint_states', JS, joint_state(
            names, v[:-1] if k == n // 3 + 70 else v, stamp, frame,
            None if n // 3 + 110 <= k < n // 3 + 116 else rng, k == n // 3 + 100)))
    return msgs


def read_all(path):
    """[(topic, t, bytes)] in rosbags' reading order."""
    with Reader(path) as r:
        return [(c.topic, t, bytes(raw)) for c, t, raw in r.messages()]


def _by_topic(messages):
    out = {}
    for topic, t, raw in messages:
        out.setdefault(topic, []).append((t, raw))
    return out


@pytest.mark.parametrize('name,storage_in,storage_out,ignore', [
    ('ur5e', 'mcap', 'mcap', False), ('panda', 'sqlite3', 'sqlite3', False),
    ('kuka_kr5', 'mcap', 'sqlite3', True)])
def test_columns_and_rows_give_what_message_by_message_gives(tmp_path, monkeypatch, name,
                                                             storage_in, storage_out,
                                                             ignore):
    robot = load_robot(name)
    src = write_bag(tmp_path / 'in', storage_in, recording(robot, 1200, seed=len(name)))
    monkeypatch.setattr(convert, 'CHUNK', 256)           # many blocks, runs across them
    fast = convert_bag(src, tmp_path / 'fast', robot, ignore_timestamp=ignore,
                       storage=storage_out)
    monkeypatch.setattr(bag_merge, '_LAYOUT_CHANGES', 0)   # the merger, message by message
    monkeypatch.setattr(convert, 'CHUNK', 4096)
    slow = convert_bag(src, tmp_path / 'slow', robot, ignore_timestamp=ignore,
                       storage=storage_out)
    assert fast.lines()[1:] == slow.lines()[1:]
    assert (fast.messages_out, fast.complete, fast.partial, fast.twists) == \
        (slow.messages_out, slow.complete, slow.partial, slow.twists)
    # NaN, length mismatch, and (stamped by the message, not the recording) two older stamps
    assert fast.complete > 1000 and fast.partial == 3
    # no twist: the 20 states of the second publisher (it names one joint of the chain, so no
    # velocity of the others), the 6 without velocities and the NaN velocity
    assert fast.complete - fast.twists == 20 + 6 + 1
    assert sum(fast.rejected.values()) == 4 - 2 * ignore
    got, want = read_all(tmp_path / 'fast'), read_all(tmp_path / 'slow')
    assert _by_topic(got) == _by_topic(want)
    # in time order; at one time, a joint state before its outputs, those in the node's order
    assert [t for _, t, _ in got] == sorted(t for _, t, _ in got)
    order = {'/joint_states': 0, '/tf': 1, '/dh_kinematics/poses': 2,
             '/dh_kinematics/end_effector_pose': 3, '/dh_kinematics/end_effector_twist': 4}
    for (ta, a, _), (tb, b, _) in zip(got, got[1:]):
        if ta == tb and a in order and b in order:
            assert order[a] < order[b] or b == '/joint_states', (a, b)


def test_template_rows_are_the_template_filled_message_by_message():
    rng = np.random.default_rng(5)

    def serialize(values, stamp):            # a message shape with padding and two stamps
        return b'\x00\x01\x00\x00' + b''.join(
            np.array(stamp, '<u4').tobytes() + b'frame\x00\x00\x00' + v.tobytes()
            for v in values)

    t = Template(serialize, 3, 3, [2, 0, 1])
    values = rng.normal(size=(50, 4, 7))
    sec = rng.integers(-2**31, 2**31, 50)
    nanosec = rng.integers(0, 10**9, 50)
    rows = t.fill_rows(values, sec, nanosec)
    for j in range(50):
        assert rows[j].tobytes() == t.fill(values[j], (int(sec[j]) % 2**32, int(nanosec[j])))
    wide = np.zeros((50, t.size + 10), dtype=np.uint8)
    t.fill_rows(values, sec, nanosec, wide[:, 4:4 + t.size])
    assert (wide[:, 4:4 + t.size] == rows).all() and not wide[:, :4].any()


def _rosbags_order(path):
    with Reader(path) as r:
        ids = {c.id: c.topic for c in r.connections}
        return [(c.id, t, bytes(raw)) for c, t, raw in r.messages()], ids


def _batched(path):
    with Reader(path) as r:
        out = []
        for ids, ts, raws in message_batches(r):
            out += [(int(i), int(t), bytes(raw)) for i, t, raw in zip(ids, ts, raws)]
        return out


def test_message_batches_yield_what_rosbags_reader_yields(tmp_path, monkeypatch):
    """Several chunks (rosbags starts one per MiB), topics at equal times, both storages,
    a bag this package wrote, and one whose chunks overlap in time (rosbags' reader then)."""
    rng = np.random.default_rng(2)
    msgs = []
    for k in range(3000):
        t = T0 + (k // 3) * 1000                     # three messages at every time
        topic = ('/a', '/b', '/c')[int(rng.integers(3))]
        msgs.append((t, topic, STRING, bytes(TS.serialize_cdr(
            TS.types[STRING](data='x' * int(rng.integers(0, 900))), STRING))))
    for storage in ('mcap', 'sqlite3'):
        path = write_bag(tmp_path / storage, storage, msgs)
        want, _ = _rosbags_order(path)
        assert _batched(path) == want and len(want) == 3000
    with Reader(tmp_path / 'mcap') as r:
        assert len(r.storage.storages[0].chunks) > 1
    # overlapping chunks: times go back across a chunk boundary
    late = [(t + (2 * 10**6 if i < 1500 else 0), *rest) for i, (t, *rest) in enumerate(msgs)]
    path = write_bag(tmp_path / 'overlap', 'mcap', late)
    want, _ = _rosbags_order(path)
    assert _batched(path) == want and [t for _, t, _ in want] == sorted(t for _, t, _ in want)
    robot = load_robot('ur5e')
    monkeypatch.setattr(convert, 'CHUNK', 100)
    convert_bag(write_bag(tmp_path / 'js', 'mcap', recording(robot, 500, 1)),
                tmp_path / 'converted', robot)
    want, ids = _rosbags_order(tmp_path / 'converted')
    assert _batched(tmp_path / 'converted') == want and len(set(ids.values())) == 7


def _full_disk(monkeypatch, storage):
    """Make the output's writer thread fail as a full disk would."""
    if storage == 'sqlite3':
        monkeypatch.setattr(bag_writer, '_INSERT', 'INSERT INTO full_disk VALUES(?, ?, ?)')
        return 'OperationalError'
    start = bag_writer._WriteBehind.__init__

    class Full:
        def __init__(self, f):
            self.f = f

        def tell(self):
            return self.f.tell()

        def write(self, b):
            raise OSError(28, 'No space left on device')

        def close(self):
            self.f.close()
    monkeypatch.setattr(bag_writer._WriteBehind, '__init__', lambda self, f: start(self, Full(f)))
    return 'No space left on device'


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_a_writer_thread_failing_is_one_error_and_no_output(tmp_path, monkeypatch, storage):
    robot = load_robot('ur5e')
    src = write_bag(tmp_path / 'in', 'mcap', recording(robot, 300, 4))
    want = _full_disk(monkeypatch, storage)
    monkeypatch.setattr(convert, 'CHUNK', 64)
    with pytest.raises(BagError, match=want) as exc:
        convert_bag(src, tmp_path / 'out', robot, storage=storage)
    assert '\n' not in str(exc.value) and str(tmp_path / 'out') in str(exc.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['in']


def test_an_mcap_index_that_does_not_match_its_chunk_is_refused(tmp_path):
    robot = load_robot('ur5e')
    src = write_bag(tmp_path / 'in', 'mcap', recording(robot, 200, 6))
    f = next((tmp_path / 'in').glob('*.mcap'))
    with Reader(tmp_path / 'in') as r:
        chunk = r.storage.storages[0].chunks[0]
    data = bytearray(f.read_bytes())
    at = min(chunk.message_index_offsets.values()) + 15 + 8   # the first entry's offset
    data[at] ^= 0x08
    f.write_bytes(bytes(data))
    with pytest.raises(BagError, match='unreadable .*index does not match'):
        convert_bag(src, tmp_path / 'out', robot)
    assert not (tmp_path / 'out').exists()


def robot_static(robot):
    from dh_kinematics.outputs import output_layout
    return [1] if output_layout(robot).static else []


def test_an_mcap_file_of_the_mcap_library_is_read_from_its_indexes(tmp_path):
    """Another writer (mcap_ros2: zstd chunks with CRCs, as ros2 bag writes them; no type
    hashes, as in a Humble bag): the batches are rosbags' messages, from every chunk's index,
    and the file converts, the hashes (standard and custom types) filled in."""
    writer = pytest.importorskip('mcap_ros2.writer')
    from dh_kinematics.bag.read import _indexed_chunks, storages
    robot = load_robot('ur5e')
    text, _ = TS.generate_msgdef(JS, ros_version=2)
    path = tmp_path / 'run.mcap'
    with open(path, 'wb') as f:
        w = writer.Writer(f, chunk_size=4096)
        schema = w.register_msgdef(JS, text)
        custom = w.register_msgdef('my_pkg/msg/Thing', 'int32 x\nfloat64[] y\n')
        for k in range(400):
            t = T0 + k * 10**6
            if k % 100 == 5:
                w.write_message('/thing', custom, {'x': k, 'y': [0.5]}, log_time=t - 1,
                                publish_time=t - 1)
            w.write_message('/joint_states', schema, {
                'header': {'stamp': {'sec': t // 10**9, 'nanosec': t % 10**9}, 'frame_id': ''},
                'name': list(robot.joint_names), 'position': [0.001 * k] * robot.n,
                'velocity': [], 'effort': []}, log_time=t, publish_time=t)
        w.finish()
    want, ids = _rosbags_order(path)
    with Reader(path) as r:
        chunks = [_indexed_chunks(s) for s in storages(r)]
    assert len(chunks) == 1 and len(chunks[0]) > 10
    assert _batched(path) == want and len(want) == 404
    s = convert_bag(path, tmp_path / 'out', robot)
    out = read_all(tmp_path / 'out')
    assert s.complete == 400 and s.messages_out == len(out) == 1604 + len(robot_static(robot))
    got = _by_topic(out)
    assert got['/joint_states'] + got['/thing'] == \
        [(t, raw) for i, t, raw in want if ids[i] == '/joint_states'] + \
        [(t, raw) for i, t, raw in want if ids[i] == '/thing']
    assert len(got['/tf']) == len(got['/dh_kinematics/poses']) == 400
    with Reader(tmp_path / 'out') as r:
        hashes = {c.topic: c.digest for c in r.connections}
    assert hashes['/joint_states'] == TS.hash_rihs01(JS)
    assert hashes['/thing'].startswith('RIHS01_') and len(hashes['/thing']) == 71
