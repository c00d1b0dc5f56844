"""The node's merging of joint states, over a block of recorded messages at once (no ROS).

:class:`RecordedJointStates` gives, for a block of recorded JointState bytes, what the node's
:class:`~dh_kinematics.joint_state.JointStateMerger` gives message by message: which messages
are accepted, the merged q after each, its stamp, the chain's joint velocities the node would
take for its twist, and the rejections by reason. Every message
may go through the merger one by one; runs of messages in one publisher's byte layout
(:class:`~dh_kinematics.bag.joint_state_cdr.JointStateLayout`), each with finite positions and a
stamp no older than the one before, are merged as arrays instead: the merger would accept each
of them and change nothing but those joints' positions and stamps (and, naming the chain, the
velocities for the twist).
"""

from collections import Counter
from dataclasses import dataclass
import re
from typing import List, Optional

import numpy as np

from .joint_state_cdr import JointStateParser
from ..joint_state import JointStateMerger
from ..outputs import OutputLayout

#: Layouts a block may switch to before the rest of it goes message by message (publishers
#: that alternate gain nothing from columns).
_LAYOUT_CHANGES = 4
_NS = 1_000_000_000


@dataclass
class Accepted:
    """The accepted joint states of a block, in order, with what the node outputs for each."""

    index: np.ndarray       #: (a,) the states' places in the block
    t: np.ndarray           #: (a,) int64 recording times (ns)
    sec: np.ndarray         #: (a,) int64 output stamps
    nanosec: np.ndarray     #: (a,) int64
    Q: np.ndarray           #: (a, n) merged q, 0 for joints not known yet
    complete: np.ndarray    #: (a,) bool: every joint known (all outputs)
    #: (a,) bool: every joint of the chain known (poses written, as the node publishes them)
    poses: np.ndarray
    #: per state: None when every joint is known (all outputs), else the layout.tf rows known
    rows: List[Optional[tuple]]
    #: (a, n) the chain's joint velocities of the newest state naming the chain's joints (0
    #: where ``twist`` is False)
    QD: np.ndarray
    #: (a,) bool: poses written and those velocities known (the node publishes the twist)
    twist: np.ndarray


class _Columns:
    """One layout's candidates among a block's messages from ``start`` on, as arrays."""

    def __init__(self, layout, idx, at, order, n_chain, raws, ts, start, ignore_timestamp):
        m = len(raws)
        self.idx = idx
        #: whether the layout names a joint of the chain; then each candidate's chain
        #: velocities (m, n) and whether it has them all, finite (as the merger decides)
        self.names_chain = bool((idx < n_chain).any())
        self.qd = np.zeros((m, n_chain))
        self.has_qd = np.zeros(m, dtype=bool)
        self.ok = np.zeros(m, dtype=bool)
        self.vals = np.zeros((m, len(idx)))
        self.stamp = np.zeros(m)
        self.sec = np.zeros(m, dtype=np.int64)
        self.nanosec = np.zeros(m, dtype=np.int64)
        lens = np.fromiter(map(len, raws[start:]), dtype=np.int64, count=m - start)
        sel = start + np.flatnonzero(lens == layout.size)
        if len(sel):
            rows = np.frombuffer(b''.join([raws[i] for i in sel.tolist()]),
                                 np.uint8).reshape(len(sel), layout.size)
            vals = layout.positions(rows)[:, at]
            sec, nanosec = layout.stamps(rows)
            own = ts[sel]                     # the node's clock: the recording time, here
            zero = (sec == 0) & (nanosec == 0) | ignore_timestamp
            sec, nanosec = np.where(zero, own // _NS, sec), np.where(zero, own % _NS, nanosec)
            self.ok[sel] = layout.matches(rows) & np.isfinite(vals).all(1)
            self.vals[sel], self.sec[sel], self.nanosec[sel] = vals, sec, nanosec
            self.stamp[sel] = sec + nanosec * 1e-9           # as the merger is given it
            if order is not None and layout.kv == layout.k:
                qd = layout.velocities(rows)[:, list(order)]
                self.qd[sel], self.has_qd[sel] = qd, np.isfinite(qd).all(1)
        # a run goes on while its next message is a candidate no older than the one before
        goes_on = self.ok[1:] & (self.stamp[1:] >= self.stamp[:-1])
        self._breaks = 1 + np.flatnonzero(~goes_on)

    def run_end(self, i):
        """Return the end of the run that starts at candidate i."""
        k = np.searchsorted(self._breaks, i + 1)
        return int(self._breaks[k]) if k < len(self._breaks) else len(self.ok)


class RecordedJointStates:
    """Merge blocks of recorded JointState bytes exactly as the node merges live messages.

    Parameters
    ----------
    merger : JointStateMerger
        The node's merger (its state carries over from block to block).
    layout : OutputLayout
        Which /tf rows a partial state has.
    parser : JointStateParser
    ignore_timestamp : bool
        Stamp every state with its recording time, as the node stamps with its clock.
    rejected : Counter
        Rejections are counted here by reason.

    """

    def __init__(self, merger: JointStateMerger, layout: OutputLayout,
                 parser: JointStateParser, ignore_timestamp: bool, rejected: Counter):
        self.merger, self.layout, self.parser = merger, layout, parser
        self.ignore_timestamp, self.rejected = ignore_timestamp, rejected
        self.complete = self.partial = 0
        #: (JointStateLayout, robot indices, message indices, chain order)
        self._cdr = None
        #: the chain's velocities of the newest accepted state naming the chain (node: _qd)
        self._qd = None

    def block(self, raws, ts) -> Accepted:
        """Merge one block of messages: raw bytes and recording times, in order."""
        ts = np.asarray(ts, dtype=np.int64)
        m, n = len(raws), len(self.merger.names)
        Q = np.zeros((m, n))
        self._QD = np.zeros((m, self.merger.n_chain))
        self._has_qd = np.zeros(m, dtype=bool)
        self._chain = np.zeros(m, dtype=bool)
        sec, nanosec = np.zeros(m, dtype=np.int64), np.zeros(m, dtype=np.int64)
        keep = np.zeros(m, dtype=bool)
        rows = {}
        cols = self._columns(raws, ts, 0)
        changes = 0
        i = 0
        while i < m:
            if cols is not None and cols.ok[i] and \
                    cols.stamp[i] >= self.merger.stamps[cols.idx].max():
                j = cols.run_end(i)
                self._run(cols, i, j, Q, sec, nanosec, keep, rows)
                i = j
                continue
            if self._one(raws[i], int(ts[i]), i, Q, sec, nanosec, keep, rows) and \
                    changes < _LAYOUT_CHANGES and self._new_layout(raws[i]):
                changes += 1
                cols = self._columns(raws, ts, i + 1)
            i += 1
        kept = np.flatnonzero(keep)
        partial = np.zeros(m, dtype=bool)
        partial[list(rows)] = True
        has_poses = bool(self.layout.poses)
        poses = has_poses & (~partial[kept] | self._chain[kept])
        twist = poses & self._has_qd[kept]
        QD = np.where(twist[:, None], self._QD[kept], 0.0)
        return Accepted(kept, ts[kept], sec[kept], nanosec[kept], Q[kept], ~partial[kept], poses,
                        [rows.get(k) for k in kept.tolist()] if rows else [None] * len(kept),
                        QD, twist)

    def _columns(self, raws, ts, start):
        if self._cdr is None or start >= len(raws):
            return None
        layout, idx, at, order = self._cdr
        return _Columns(layout, idx, at, order, self.merger.n_chain, raws, ts, start,
                        self.ignore_timestamp)

    def _new_layout(self, raw):
        """After accepting raw: take its layout if it is not the current one; True if taken."""
        if self._cdr is not None and len(raw) == self._cdr[0].size and \
                self._cdr[0].matches(np.frombuffer(raw, np.uint8)[None])[0]:
            return False
        layout = self.parser.layout(raw)
        mapped = None if layout is None else self.merger.indices(layout.names)
        if mapped is None or len(layout.names) != layout.k:
            return False
        self._cdr = (layout, *mapped)
        return True

    def _run(self, cols, i, j, Q, sec, nanosec, keep, rows):
        """Merge candidates i..j-1, each accepted, as arrays."""
        merger, idx = self.merger, cols.idx
        Q[i:j] = merger.q
        Q[i:j, idx] = cols.vals[i:j]
        merger.q[idx] = cols.vals[j - 1]
        merger.stamps[idx] = cols.stamp[j - 1]
        sec[i:j], nanosec[i:j] = cols.sec[i:j], cols.nanosec[i:j]
        if cols.names_chain:
            self._QD[i:j], self._has_qd[i:j] = cols.qd[i:j], cols.has_qd[i:j]
            self._qd = cols.qd[j - 1] if cols.has_qd[j - 1] else None
        elif self._qd is not None:
            self._QD[i:j], self._has_qd[i:j] = self._qd, True
        known = np.isfinite(merger.q)
        if known.all():
            self.complete += j - i
            keep[i:j] = True
            return
        self.partial += j - i
        tf_rows = self._known_rows(known)
        chain = self.merger.chain_complete
        if tf_rows or chain:
            Q[i:j, ~known] = 0.0
            keep[i:j] = True
            self._chain[i:j] = chain
            rows.update(dict.fromkeys(range(i, j), tf_rows))

    def _known_rows(self, known):
        return tuple(np.flatnonzero(known[self.layout.tf_joint]).tolist())

    def _one(self, raw, t, i, Q, sec, nanosec, keep, rows):
        """Merge one message through the merger; return True if it was accepted."""
        try:
            names, positions, velocities, s, ns = self.parser(raw)
        except ValueError as exc:
            # counted by kind: the numbers in the message (lengths, offsets) left out
            self.rejected[f'corrupt JointState: {re.sub("[0-9]+", "N", str(exc))}'] += 1
            return False
        if self.ignore_timestamp or (s == 0 and ns == 0):
            s, ns = t // _NS, t % _NS          # the node's clock, then
        res = self.merger.update(names, positions, s + ns * 1e-9, velocities)
        if not res.accepted:
            self.rejected[_reason(res.reason)] += 1
            return False
        if res.names_chain:
            self._qd = res.chain_velocity
        if self._qd is not None:
            self._QD[i], self._has_qd[i] = self._qd, True
        q = self.merger.q
        known = np.isfinite(q)
        sec[i], nanosec[i] = s, ns
        if known.all():
            self.complete += 1
            Q[i], keep[i] = q, True
            return True
        self.partial += 1
        tf_rows = self._known_rows(known)
        chain = self.merger.chain_complete
        if tf_rows or chain:
            Q[i], keep[i], rows[i] = np.where(known, q, 0.0), True, tf_rows
            self._chain[i] = chain
        return True


_REASONS = (('appears twice', 'a joint name appears twice'),
            ('entries but position has', 'name and position differ in length'),
            ('is older than', 'stamp older than the last accepted for its joints'),
            ('position of joint', 'a position is not finite'),
            ('no joint of this robot', 'no joint of this robot in the message'),
            ('empty JointState', 'empty JointState (no names)'))


def _reason(text):
    """Return the kind of a rejection, without its values (for counting)."""
    return next((label for key, label in _REASONS if key in text), text)
