"""Recorded sensor_msgs/JointState bytes (CDR) -> names, positions, velocities and stamps.

Without ROS. :class:`JointStateParser` reads one message. :class:`JointStateLayout` reads many
at once: a publisher serializes the same names, frame id and counts every time, so messages
whose bytes up to the velocities equal those of one message the parser read (stamp and
positions excepted) are that message with other stamps, positions and velocities, and are read
as columns of an (N, size) byte array.
"""

import struct
from typing import Optional

import numpy as np

JOINT_STATE = 'sensor_msgs/msg/JointState'
_CDR_LE = b'\x00\x01'


def _align(pos, n):
    """Round pos (counted from the CDR header's start; 4 header bytes) up to n."""
    return 4 + ((pos - 4 + n - 1) & ~(n - 1))


class JointStateParser:
    """sensor_msgs/JointState from CDR bytes: (names, positions (k,), velocities, sec, nanosec).

    Little-endian CDR is read directly, the name list reused while its bytes repeat (a
    publisher's layout never changes); anything else goes to rosbags' deserializer. Raises
    ValueError for bytes that are not a JointState.
    """

    def __init__(self, typestore):
        self._typestore = typestore
        self._names_raw, self._names = None, None

    def __call__(self, raw):
        """Return (names, positions, velocities, sec, nanosec) of one message."""
        raw = bytes(raw)
        if raw[:2] == _CDR_LE:
            try:
                names, at, k, v_at, kv, sec, nanosec = self._little_endian(raw)
                return (names, np.frombuffer(raw, '<f8', k, at),
                        np.frombuffer(raw, '<f8', kv, v_at), sec, nanosec)
            except (struct.error, ValueError, IndexError, UnicodeDecodeError):
                pass                       # let the full deserializer say what is wrong
        try:
            m = self._typestore.deserialize_cdr(raw, JOINT_STATE)
        except Exception as exc:  # noqa: B902 -- any failure of the bytes is a bad message
            raise ValueError(f'not a JointState ({type(exc).__name__}: {exc})') from None
        return (list(m.name), np.asarray(m.position, dtype=np.float64),
                np.asarray(m.velocity, dtype=np.float64), m.header.stamp.sec,
                m.header.stamp.nanosec)

    def layout(self, raw) -> Optional['JointStateLayout']:
        """Return the byte layout of a message this parser reads directly, else None."""
        raw = bytes(raw)
        if raw[:2] != _CDR_LE:
            return None
        try:
            names, at, k, v_at, kv, _, _ = self._little_endian(raw)
        except (struct.error, ValueError, IndexError, UnicodeDecodeError):
            return None
        return JointStateLayout(raw, names, at, k, v_at, kv)

    def _little_endian(self, raw):
        """Return (names, positions' byte offset and count, velocities' ditto, sec, nanosec)."""
        sec, nanosec = struct.unpack_from('<iI', raw, 4)
        (n,) = struct.unpack_from('<I', raw, 12)
        start = _align(16 + n, 4)          # after header.frame_id
        (count,) = struct.unpack_from('<I', raw, start)
        if count > len(raw):
            raise ValueError('name count past the end')
        pos = start + 4
        if self._names is not None and raw.startswith(self._names_raw, start):
            names, pos = self._names, start + len(self._names_raw)
        else:
            names = []
            for _ in range(count):
                (n,) = struct.unpack_from('<I', raw, pos)
                if n < 1 or pos + 4 + n > len(raw) or raw[pos + 3 + n] != 0:
                    raise ValueError('bad string')
                names.append(raw[pos + 4:pos + 3 + n].decode())
                pos = _align(pos + 4 + n, 4)
            self._names_raw, self._names = raw[start:pos], names
        (k,) = struct.unpack_from('<I', raw, pos)
        at = _align(pos + 4, 8) if k else pos + 4
        if at + 8 * k > len(raw):
            raise ValueError('position past the end')
        (kv,) = struct.unpack_from('<I', raw, at + 8 * k)
        v_at = _align(at + 8 * k + 4, 8) if kv else at + 8 * k + 4
        if v_at + 8 * kv > len(raw):
            raise ValueError('velocity past the end')
        return names, at, k, v_at, kv, sec, nanosec


class JointStateLayout:
    """Where one publisher's JointState keeps its stamp, positions and velocities.

    A message of the same size whose bytes equal the reference's everywhere before the
    velocities, stamp and positions excepted, is what :class:`JointStateParser` reads as the
    reference's names with the stamp, positions and velocities found at the same offsets (the
    parser reads nothing after the velocities). Rows are (N, size) uint8 arrays of such
    candidate messages.
    """

    def __init__(self, raw: bytes, names, at: int, k: int, v_at: int, kv: int):
        self.size, self.names, self.k, self.kv = len(raw), list(names), k, kv
        self._at, self._v_at = at, v_at
        self._ref = np.frombuffer(raw, np.uint8)

    def matches(self, rows: np.ndarray) -> np.ndarray:
        """Return (N,) bool: which rows are the reference's layout."""
        ref, at, end = self._ref, self._at, self._at + 8 * self.k
        return (rows[:, :4] == ref[:4]).all(1) & (rows[:, 12:at] == ref[12:at]).all(1) & \
            (rows[:, end:self._v_at] == ref[end:self._v_at]).all(1)

    def positions(self, rows: np.ndarray) -> np.ndarray:
        """Return (N, k) float64: each row's positions."""
        return np.ascontiguousarray(rows[:, self._at:self._at + 8 * self.k]).view('<f8')

    def velocities(self, rows: np.ndarray) -> np.ndarray:
        """Return (N, kv) float64: each row's velocities."""
        return np.ascontiguousarray(rows[:, self._v_at:self._v_at + 8 * self.kv]).view('<f8')

    @staticmethod
    def stamps(rows: np.ndarray):
        """Return (sec (N,) int64, nanosec (N,) int64): each row's header stamp."""
        head = np.ascontiguousarray(rows[:, 4:12])
        return (head[:, :4].copy().view('<i4')[:, 0].astype(np.int64),
                head[:, 4:].copy().view('<u4')[:, 0].astype(np.int64))
