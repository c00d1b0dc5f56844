"""Pre-serialized output messages whose stamps and pose values are patched in place.

rclpy converts a message to C and serializes it field by field on every publish (~60 us for a
TFMessage of 15 transforms). The streamed outputs change only in their stamps and doubles, so
each is serialized once per robot, with a unique sentinel in every slot that changes, and the
sentinels' byte offsets are found in the result. Publishing is then one compiled call that
computes the transforms and writes them into copies of those bytes, and ``publish(bytes)``
(rclpy's raw path). The layout is whatever the middleware's serializer produced; nothing here
encodes CDR by hand, and a layout that does not match the assumptions (one match per
sentinel, 7 contiguous doubles per pose, little-endian host and stream) raises at
construction, so the caller can keep the message path.
"""

import struct
import sys

import numba
import numpy as np
from rclpy.serialization import serialize_message

from .._kernels import _affine_product, _fk_into, _unpack, dh_matrix
from ..transforms._kernels import _quaternion_from_matrix

_POSE_BYTES = 7 * 8        # x y z, then qx qy qz qw: one run of 7 float64
_JIT = dict(cache=True, nogil=True, fastmath=False, error_model='numpy')


@numba.njit(**_JIT)
def pose_values(T):
    """Return (k, 7) rows x, y, z, qx, qy, qz, qw (REP 103, w >= 0) of transforms T (k, 4, 4)."""
    k = T.shape[0]
    vals, quat = np.empty((k, 7)), np.empty(4)
    for i in range(k):
        vals[i, 0], vals[i, 1], vals[i, 2] = T[i, 0, 3], T[i, 1, 3], T[i, 2, 3]
        _quaternion_from_matrix(T[i], quat)
        vals[i, 3], vals[i, 4], vals[i, 5], vals[i, 6] = quat[0], quat[1], quat[2], quat[3]
    return vals


@numba.njit(**_JIT)
def _patched(template, pose_at, vals, stamp_at, sec, nanosec):
    out = template.copy()
    src = vals.ravel().view(np.uint8)
    for i in range(pose_at.shape[0]):
        for b in range(_POSE_BYTES):
            out[pose_at[i] + b] = src[i * _POSE_BYTES + b]
    st = np.empty(2, dtype=np.uint32)
    st[0], st[1] = np.uint32(sec & 0xFFFFFFFF), np.uint32(nanosec)   # int32 sec: two's complement
    sb = st.view(np.uint8)
    for j in range(stamp_at.shape[0]):
        for b in range(8):
            out[stamp_at[j] + b] = sb[b]
    return out


def _sentinel(k, j):
    return 1.0e300 + k * 1.0e290 + j * 1.0e288   # never a real pose value, distinct for all k, j


def _find_one(raw, pattern, what):
    i = raw.find(pattern)
    if i < 0 or raw.find(pattern, i + 1) >= 0:
        raise ValueError(f'serialized template: {what} not found exactly once')
    return i


class SerializedTemplate:
    """Serialized message with k pose slots (7 doubles each) and s stamp slots.

    Parameters
    ----------
    msg : ROS message
        Filled by the caller's ``fill(msg, values, stamps)`` before serialization.
    fill : callable
        ``fill(msg, values (k, 7), stamps [(sec, nanosec)] * s)`` writes the slots.
    k, s : int
        Number of pose slots and stamp slots.

    """

    def __init__(self, msg, fill, k, s):
        if sys.byteorder != 'little':
            raise ValueError('serialized template: big-endian host')
        values = np.array([[_sentinel(i, j) for j in range(7)] for i in range(k)])
        stamps = [(0x5EC0_0000 + i, 0x7A5E_0000 + i) for i in range(s)]
        fill(msg, values, stamps)
        raw = serialize_message(msg)
        if raw[:2] != b'\x00\x01':            # encapsulation: plain CDR, little-endian
            raise ValueError(f'serialized template: encapsulation {raw[:4]!r} not CDR_LE')
        pose_at = []
        for i in range(k):
            at = _find_one(raw, struct.pack('<d', values[i, 0]), f'pose {i}')
            if raw[at:at + _POSE_BYTES] != values[i].tobytes():
                raise ValueError(f'serialized template: pose {i} is not 7 contiguous doubles')
            pose_at.append(at)
        stamp_at = [_find_one(raw, struct.pack('<iI', *st), f'stamp {i}')
                    for i, st in enumerate(stamps)]
        #: (template bytes, byte offset of each pose slot, byte offset of each stamp slot)
        self.parts = (np.frombuffer(raw, dtype=np.uint8).copy(),
                      np.array(pose_at, dtype=np.int64), np.array(stamp_at, dtype=np.int64))


@numba.njit(**_JIT)
def _stream_bytes(q, packed, F_inv, motion, tf, poses, ee, sec, nanosec):
    """Return the three streamed messages of one complete q, serialized: (tf, poses, ee).

    ``tf``, ``poses``, ``ee`` are (template, pose offsets, stamp offsets) triples. /tf holds
    A_i (frame i-1 -> i) per joint, each followed by A_i F_i^-1 (the joint's URDF link) when
    ``motion``; poses holds T_1^0 .. T_n^0 (and the tool), ee the last of them.
    """
    n = q.shape[0]
    params, modified, T_tool, has_tool = _unpack(n, packed)
    per = 2 if motion else 1
    A_tf = np.empty((per * n, 4, 4))
    for i in range(n):
        dh_matrix(q[i], params[i], modified, A_tf[per * i])
        if motion:
            _affine_product(A_tf[2 * i], F_inv[i], A_tf[2 * i + 1])
    frames = np.empty((n + 1 + (1 if has_tool else 0), 4, 4))
    _fk_into(q, params, modified, T_tool, has_tool, np.empty((4, 4)), frames)
    vals = pose_values(frames[1:])
    return (_patched(tf[0], tf[1], pose_values(A_tf), tf[2], sec, nanosec),
            _patched(poses[0], poses[1], vals, poses[2], sec, nanosec),
            _patched(ee[0], ee[1], vals[vals.shape[0] - 1:], ee[2], sec, nanosec))


class StreamTemplates:
    """The /tf, ~/poses and ~/end_effector_pose templates of one robot, filled in one call."""

    def __init__(self, robot, F_inv, motion, tf, poses, ee):
        self._robot, self._F_inv, self._motion = robot, np.ascontiguousarray(F_inv), motion
        self._args = (tf.parts, poses.parts, ee.parts)

    def serialize(self, q, stamp):
        """Return (tf, poses, ee) message bytes for the complete joint vector q and a stamp."""
        out = _stream_bytes(q, self._robot.kernel_pack, self._F_inv, self._motion,
                            *self._args, stamp[0], stamp[1])
        return out[0].tobytes(), out[1].tobytes(), out[2].tobytes()
