"""Recorded joint states -> /tf, /tf_static, poses, end_effector_pose and _twist, offline.

:func:`convert_bag` reads a rosbag2 (sqlite3 or MCAP storage, with the ``rosbags`` library)
and writes a new one with every original message plus, for each joint state, what the node
would have published for it: the same merging of partial messages (:class:`JointStateMerger`,
remaps, rejection reasons), the same stamps (the JointState's; its recording time for a zero
stamp or with ``ignore_timestamp``, where the node would take its clock), the same values
(:func:`~dh_kinematics.outputs.output_values_batch`, bit for bit the node's kernel) and the
same bytes (messages serialized once by rosbags and patched, :mod:`.serialized`); the twist
where the node publishes one (the newest joint state naming the chain has velocities for all of
its joints; the node sends it to subscribers only, a conversion always). No ROS. Outputs are
logged at the recording time of their joint state, in time order with the original messages.
The output appears only when complete: it is written beside OUT and renamed at the end.
"""

from collections import Counter
from dataclasses import dataclass, field
import os
from pathlib import Path
import shutil
import sqlite3
import time
from typing import Callable, Dict, List, Optional

import numpy as np

from .joint_state_cdr import JOINT_STATE, JointStateParser
from .merge import RecordedJointStates
from .read import message_batches, storages
from ..joint_state import JointStateMerger
from ..outputs import output_layout, output_values_batch, OutputLayout
from ..robot import Robot
from ..serialized import Template
from ..transforms.homogeneous import position_quaternion_from_transform

TF_MESSAGE = 'tf2_msgs/msg/TFMessage'
POSE_ARRAY = 'geometry_msgs/msg/PoseArray'
POSE_STAMPED = 'geometry_msgs/msg/PoseStamped'
TWIST_STAMPED = 'geometry_msgs/msg/TwistStamped'
#: Joint states merged, computed and written together (one compiled call, one MCAP chunk).
CHUNK = 4096
#: Other messages held before a block is written, at most (bytes).
BLOCK_BYTES = 16 * 2**20


class BagError(Exception):
    """Input the conversion cannot use (one line naming it); nothing is written."""


@dataclass
class BagSummary:
    """What a conversion read and wrote."""

    messages_in: int = 0
    messages_out: int = 0
    joint_states: int = 0
    #: joint states with every joint known: /tf, poses and end_effector_pose written
    complete: int = 0
    #: end_effector_twist messages written (states whose chain velocities were known)
    twists: int = 0
    #: accepted joint states before every joint was known: /tf of the known joints only
    partial: int = 0
    #: rejected joint states by reason (the node's log line without values)
    rejected: Counter = field(default_factory=Counter)
    seconds: float = 0.0

    def lines(self) -> List[str]:
        """Return the summary as the CLI prints it."""
        out = [f'{self.messages_in} messages in, {self.messages_out} out; '
               f'{self.joint_states} joint states: {self.complete} with all outputs, '
               f'{self.partial} partial (/tf of the known joints), '
               f'{sum(self.rejected.values())} rejected; {self.twists} end_effector_twist; '
               f'{self.seconds:.1f} s']
        out += [f'  rejected {n}x: {reason}' for reason, n in self.rejected.most_common()]
        return out


def _typestore():
    try:
        from rosbags.typesys import get_typestore, Stores
    except ImportError:
        raise BagError('the bag command needs the rosbags library: pip install rosbags') \
            from None
    return get_typestore(Stores.ROS2_JAZZY)


class OutputSerializer:
    """The node's outputs for a layout as CDR bytes, from rosbags' serializer."""

    def __init__(self, layout: OutputLayout, typestore):
        self.layout, self._ts = layout, typestore
        T = typestore.types
        self._Time, self._Header = T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header']
        self._Vector3, self._Quaternion = T['geometry_msgs/msg/Vector3'], \
            T['geometry_msgs/msg/Quaternion']
        self._Point, self._Pose = T['geometry_msgs/msg/Point'], T['geometry_msgs/msg/Pose']
        self._Transform = T['geometry_msgs/msg/Transform']
        self._TransformStamped = T['geometry_msgs/msg/TransformStamped']
        self._TFMessage, self._PoseArray = T[TF_MESSAGE], T[POSE_ARRAY]
        self._PoseStamped, self._TwistStamped = T[POSE_STAMPED], T[TWIST_STAMPED]
        self._Twist = T['geometry_msgs/msg/Twist']
        k, m = len(layout.tf), len(layout.poses)
        self._tf = self._tf_template(tuple(range(k)))
        self._partial: Dict[tuple, Template] = {}
        # a URDF tree without a chain has no poses
        self._poses = self._ee = self._twist = None
        if m:
            self._poses = Template(self._serialize_poses, m, 1, range(m))
            self._ee = Template(self._serialize_ee, 1, 1, [m - 1])
            self._twist = Template(self._serialize_twist, 1, 1, [0], width=6)

    def _header(self, stamp, frame):
        return self._Header(stamp=self._Time(sec=int(stamp[0]), nanosec=int(stamp[1])),
                            frame_id=frame)

    def _pose(self, row):
        x, y, z, qx, qy, qz, qw = (float(v) for v in row)
        return self._Pose(position=self._Point(x=x, y=y, z=z),
                          orientation=self._Quaternion(x=qx, y=qy, z=qz, w=qw))

    def tf_message(self, frames, values, stamp):
        """CDR of a TFMessage of (parent, child) frames with value rows (x y z qx qy qz qw)."""
        transforms = []
        for (parent, child), row in zip(frames, values):
            x, y, z, qx, qy, qz, qw = (float(v) for v in row)
            transforms.append(self._TransformStamped(
                header=self._header(stamp, parent), child_frame_id=child,
                transform=self._Transform(translation=self._Vector3(x=x, y=y, z=z),
                                          rotation=self._Quaternion(x=qx, y=qy, z=qz, w=qw))))
        return self._ts.serialize_cdr(self._TFMessage(transforms=transforms), TF_MESSAGE)

    def _tf_template(self, rows):
        frames = [self.layout.tf[i] for i in rows]
        return Template(lambda values, stamp: self.tf_message(frames, values, stamp),
                        len(rows), len(rows), rows)

    def _serialize_poses(self, values, stamp):
        msg = self._PoseArray(header=self._header(stamp, self.layout.base),
                              poses=[self._pose(r) for r in values])
        return self._ts.serialize_cdr(msg, POSE_ARRAY)

    def _serialize_ee(self, values, stamp):
        msg = self._PoseStamped(header=self._header(stamp, self.layout.base),
                                pose=self._pose(values[0]))
        return self._ts.serialize_cdr(msg, POSE_STAMPED)

    def _serialize_twist(self, values, stamp):
        vx, vy, vz, wx, wy, wz = (float(v) for v in values[0])
        msg = self._TwistStamped(header=self._header(stamp, self.layout.base), twist=self._Twist(
            linear=self._Vector3(x=vx, y=vy, z=vz), angular=self._Vector3(x=wx, y=wy, z=wz)))
        return self._ts.serialize_cdr(msg, TWIST_STAMPED)

    def tf(self, values, stamp, rows=None):
        """CDR of /tf: every row, or the given ones (a tuple of layout.tf indices)."""
        if rows is None:
            return self._tf.fill(values, stamp)
        t = self._partial.get(rows)
        if t is None:
            t = self._partial[rows] = self._tf_template(rows)
        return t.fill(values, stamp)

    def poses(self, values, stamp):
        """CDR of ~/poses."""
        return self._poses.fill(values, stamp)

    def end_effector(self, values, stamp):
        """CDR of ~/end_effector_pose."""
        return self._ee.fill(values, stamp)

    def twist(self, values, stamp):
        """CDR of ~/end_effector_twist: six values (linear, angular)."""
        return self._twist.fill(np.reshape(values, (1, 6)), stamp)

    def sizes(self, twist=False):
        """Bytes of /tf, ~/poses, ~/end_effector_pose (and _twist) of a complete state.

        /tf alone for a tree without a chain.
        """
        return [t.size for t in self._row_templates(twist)]

    def _row_templates(self, twist):
        return [t for t in (self._tf, self._poses, self._ee) + ((self._twist,) if twist else ())
                if t is not None]

    def fill_rows(self, columns, tf_values, pose_values, sec, nanosec, twists=None):
        """Fill columns [/tf, ~/poses, ~/end_effector_pose (, _twist)] ((N, size) each)."""
        values = (tf_values, pose_values, pose_values)
        if twists is not None:
            values += (np.asarray(twists)[:, None, :],)
        for t, v, out in zip(self._row_templates(twists is not None), values, columns):
            t.fill_rows(v, sec, nanosec, out)

    def static(self, stamp):
        """CDR of the one /tf_static message (None when the robot has no fixed frames)."""
        if not self.layout.static:
            return None
        T = np.array([t for _, _, t in self.layout.static])
        p, q = position_quaternion_from_transform(T, check=False)
        return self.tf_message([(a, b) for a, b, _ in self.layout.static], np.hstack([p, q]),
                               stamp)


def _storage_of(reader):
    """'mcap' or 'sqlite3': the input's storage (its files' reader)."""
    return 'mcap' if any('mcap' in type(x).__name__.lower() for x in storages(reader)) \
        else 'sqlite3'


def _open_reader(src):
    from rosbags.rosbag2 import Reader      # present: convert_bag asked _typestore() first
    if not Path(src).exists():
        raise BagError(f'{src}: no such file or directory')
    try:
        reader = Reader(Path(src))
        reader.open()
    except Exception as exc:  # noqa: B902 -- rosbags raises its own errors and OS / SQL ones
        detail = ' '.join(str(exc).split())       # one line (YAML errors span several)
        raise BagError(f'{src}: not a readable rosbag2 ({type(exc).__name__}: {detail})') \
            from None
    return reader


def convert_bag(src, dst, robot: Robot, joint_states: str = '/joint_states',
                node_name: str = 'dh_kinematics', frame_prefix: str = '',
                remap: Optional[Dict[str, str]] = None, ignore_timestamp: bool = False,
                storage: Optional[str] = None, urdf_frames=None,
                progress: Optional[Callable[[int, int], None]] = None,
                tree=None) -> BagSummary:
    """Write ``dst``: ``src`` with the node's outputs for each joint state; return a summary.

    Parameters
    ----------
    src, dst : path
        The input rosbag2 (a directory, sqlite3 or MCAP) and the output, which must not exist.
    robot : Robot or None
        The chain (None: a URDF tree without one; /tf and /tf_static only).
    joint_states : str
        The sensor_msgs/JointState topic.
    node_name : str
        The node whose ``~/poses`` and ``~/end_effector_pose`` are written (``/NAME/poses``).
    frame_prefix, remap, ignore_timestamp, urdf_frames
        As the node's parameters ``frame_prefix``, ``joint_name_remap`` (incoming -> model),
        ``ignore_timestamp``, and the frames of a robot imported from a URDF.
    storage : 'sqlite3' or 'mcap', optional
        The output's storage (default: the input's).
    progress : callable(done, total), optional
        Called with messages read so far.
    tree : Tree, optional
        The URDF's whole tree (:mod:`dh_kinematics.tree`): /tf and /tf_static carry every
        joint, as the node publishes them.

    Raises
    ------
    BagError
        Unreadable input, no such topic, output topics already in the input, dst existing;
        nothing is left at dst.

    """
    t_begin = time.perf_counter()
    typestore = _typestore()
    from rosbags.rosbag2 import ReaderError, StoragePlugin
    from .write import BulkWriter
    dst = Path(dst)
    if dst.exists():
        raise BagError(f'{dst}: exists (the output must be a new path)')
    if storage not in (None, 'sqlite3', 'mcap'):
        raise BagError(f'storage: {storage!r} is not sqlite3 or mcap')
    layout = output_layout(robot, frame_prefix, urdf_frames, tree)
    merger = JointStateMerger(robot, remap, tree=tree)     # ValueError for a bad remap
    reader = _open_reader(src)
    try:
        by_topic = {c.topic: c for c in reader.connections}
        conn = by_topic.get(joint_states)
        if conn is None:
            raise BagError(f'{src}: no topic {joint_states} (topics: '
                           f'{", ".join(sorted(by_topic)) or "none"})')
        if conn.msgtype != JOINT_STATE:
            raise BagError(f'{src}: {joint_states} is {conn.msgtype}, not {JOINT_STATE}')
        base = '/' + node_name.strip('/')
        topics = {'tf': '/tf', 'static': '/tf_static', 'poses': base + '/poses',
                  'ee': base + '/end_effector_pose', 'twist': base + '/end_effector_twist'}
        clash = sorted(t for t in topics.values() if t in by_topic)
        if clash:
            raise BagError(f'{src}: already has {", ".join(clash)} (convert the bag it was '
                           'recorded from, or remove those topics)')
        storage = storage or _storage_of(reader)
        # written in a hidden directory beside dst (its files named as dst's), moved at the end
        tmp = dst.parent / f'.{dst.name}.partial-{os.getpid()}'
        shutil.rmtree(tmp, ignore_errors=True)
        plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
        try:
            tmp.mkdir(parents=True)
            writer = BulkWriter(tmp / dst.name, version=9, storage_plugin=plugin)
            summary = _convert(reader, writer, conn, layout, merger, typestore, topics,
                               ignore_timestamp, progress)
            os.rename(tmp / dst.name, dst)
        except ReaderError as exc:
            raise BagError(f'{src}: unreadable ({exc})') from None
        except (OSError, sqlite3.Error) as exc:      # a full disk, say, while writing
            raise BagError(f'{src} -> {dst}: {type(exc).__name__}: {exc}') from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    finally:
        reader.close()
    summary.seconds = time.perf_counter() - t_begin
    return summary


def _latched():
    """Return the offered QoS of /tf_static: reliable, transient local, keep last 1."""
    from rosbags.interfaces import Qos, QosDurability as Durability, QosHistory as History, \
        QosLiveliness as Liveliness, QosReliability as Reliability, QosTime
    never = QosTime(sec=2147483647, nsec=4294967295)
    return [Qos(History.KEEP_LAST, 1, Reliability.RELIABLE, Durability.TRANSIENT_LOCAL, never,
                never, Liveliness.AUTOMATIC, never, False)]


def _convert(reader, writer, js_conn, layout, merger, typestore, topics, ignore_timestamp,
             progress):
    s = BagSummary()
    out = OutputSerializer(layout, typestore)
    states = RecordedJointStates(merger, layout, JointStateParser(typestore), ignore_timestamp,
                                 s.rejected)
    total = sum(c.msgcount for c in reader.connections)
    with writer:
        copied = {}
        for c in reader.connections:
            ext = c.ext
            msgdef, rihs01 = _definition(c, typestore)
            copied[c.id] = writer.add_connection(
                c.topic, c.msgtype, msgdef=msgdef, rihs01=rihs01,
                serialization_format=getattr(ext, 'serialization_format', 'cdr'),
                offered_qos_profiles=getattr(ext, 'offered_qos_profiles', ()))
        tf_c = writer.add_connection(topics['tf'], TF_MESSAGE, typestore=typestore)
        static_c = writer.add_connection(topics['static'], TF_MESSAGE, typestore=typestore,
                                         offered_qos_profiles=_latched())
        outputs = (tf_c,)
        if layout.poses:                # a URDF tree without a chain has none
            # the twist's topic is there, like the node's, also when no state has velocities
            outputs += (writer.add_connection(topics['poses'], POSE_ARRAY, typestore=typestore),
                        writer.add_connection(topics['ee'], POSE_STAMPED, typestore=typestore),
                        writer.add_connection(topics['twist'], TWIST_STAMPED,
                                              typestore=typestore))
        others, js_times, js_raws = ([], [], []), [], []
        held = 0                        # bytes of the block's other messages

        def flush():
            acc = states.block(js_raws, js_times)
            s.twists += int(acc.twist.sum())
            s.messages_out += _write_block(writer, out, others, copied[js_conn.id], outputs,
                                           js_times, js_raws, acc)
            writer.end_block()
            for x in (*others, js_times, js_raws):
                x.clear()

        for ids, ts, raws in message_batches(reader):
            if not s.messages_in and len(ts):
                t = int(ts[0])
                static = out.static((t // 1_000_000_000, t % 1_000_000_000))
                if static is not None:
                    for x, v in zip(others, (static_c, t, static)):
                        x.append(v)
            s.messages_in += len(ts)
            is_js = ids == js_conn.id
            mine = np.flatnonzero(is_js).tolist()
            s.joint_states += len(mine)
            js_times += ts[mine].tolist()
            js_raws += [raws[k] for k in mine]
            if len(mine) < len(ts):
                rest = np.flatnonzero(~is_js).tolist()
                others[0].extend([copied[i] for i in ids[rest].tolist()])
                others[1].extend(ts[rest].tolist())
                others[2].extend([raws[k] for k in rest])
                held += sum(len(raws[k]) for k in rest)
            if len(js_raws) >= CHUNK or len(others[1]) >= 4 * CHUNK or held >= BLOCK_BYTES:
                flush()
                held = 0
            if progress is not None:
                progress(s.messages_in, total)
        flush()
    s.complete, s.partial = states.complete, states.partial
    return s


def _definition(c, typestore):
    """Return (message definition, RIHS01 type hash) of an input connection for the output.

    As recorded; what the recording lacks (a Humble bag or another writer stores no type hash)
    from the Jazzy typestore, which knows the standard types, or, for another type, from the
    recorded definition; BagError if neither has it.
    """
    from rosbags.typesys import get_types_from_msg
    msgdef, rihs01 = c.msgdef.data or None, c.digest or None
    try:
        if msgdef is None:
            msgdef, _ = typestore.generate_msgdef(c.msgtype, ros_version=2)
        if rihs01 is None:
            if c.msgtype not in typestore.types:
                typestore.register(get_types_from_msg(msgdef, c.msgtype))
            rihs01 = typestore.hash_rihs01(c.msgtype)
    except Exception:  # noqa: B902 -- rosbags raises its own errors for an unknown type
        raise BagError(f'{c.topic}: {c.msgtype} has no {"type hash" if msgdef else "definition"}'
                       ' in the bag and is not a type rosbags knows') from None
    return msgdef, rihs01


def _write_block(writer, out, others, js_c, outputs, js_times, js_raws, acc):
    """Write a block's messages and outputs; return how many messages.

    Readers order messages by time, ties in the order written: at one time, a joint state
    comes before its outputs, in the node's order (/tf, ~/poses, ~/end_effector_pose,
    ~/end_effector_twist). The common case, complete states from one publisher, is written as
    rows [joint state, /tf, poses, end_effector_pose (, twist)] of one size; everything else
    message by message, first.
    """
    js_sizes = np.fromiter(map(len, js_raws), dtype=np.int64, count=len(js_raws))
    rowed = np.flatnonzero(acc.complete)
    if len(rowed):                       # the size most complete states have
        of = js_sizes[acc.index[rowed]]
        values, counts = np.unique(of, return_counts=True)
        size = int(values[np.argmax(counts)])
        rowed = rowed[of == size]
    in_rows = np.zeros(len(js_raws), dtype=bool)
    in_rows[acc.index[rowed]] = True
    single = np.flatnonzero(~in_rows).tolist()
    conns, times, raws = others
    writer.write_many(conns + [js_c] * len(single), times + [js_times[k] for k in single],
                      raws + [js_raws[k] for k in single])
    n = len(times) + len(single)
    if not len(acc.t):
        return n
    twists = bool(acc.twist.any())
    values = output_values_batch(out.layout, acc.Q, acc.QD if twists else None)
    tf_v, pose_v, twist_v = values[0], values[1], values[2] if twists else None
    # outputs of the states that are not in rows: partial (/tf of the known joints), or
    # complete from another publisher
    items = []
    for i in np.flatnonzero(~in_rows[acc.index]).tolist():
        t, stamp = int(acc.t[i]), (int(acc.sec[i]), int(acc.nanosec[i]))
        if not acc.complete[i]:
            if acc.rows[i]:
                items.append((outputs[0], t, out.tf(tf_v[i], stamp, acc.rows[i])))
        else:
            items.append((outputs[0], t, out.tf(tf_v[i], stamp)))
        if acc.poses[i]:
            items += zip(outputs[1:3], [t] * 2, (out.poses(pose_v[i], stamp),
                                                 out.end_effector(pose_v[i], stamp)))
            if acc.twist[i]:
                items.append((outputs[3], t, out.twist(twist_v[i], stamp)))
    if items:
        writer.write_many(*map(list, zip(*items)))
    n += len(items)
    for group in (rowed[~acc.twist[rowed]], rowed[acc.twist[rowed]]):
        if not len(group):
            continue
        with_twist = bool(acc.twist[group[0]])
        sizes = [size] + out.sizes(with_twist)
        stride, at = writer.row_layout(sizes)
        rows = np.empty((len(group), stride), dtype=np.uint8)
        js, *columns = [rows[:, a:a + b] for a, b in zip(at, sizes)]
        js[:] = np.frombuffer(b''.join([js_raws[k] for k in acc.index[group].tolist()]),
                              np.uint8).reshape(len(group), size)
        out.fill_rows(columns, tf_v[group], pose_v[group], acc.sec[group], acc.nanosec[group],
                      twist_v[group] if with_twist else None)
        writer.write_rows((js_c, *outputs[:len(sizes) - 1]), acc.t[group], rows, sizes)
        n += len(sizes) * len(group)
    return n
