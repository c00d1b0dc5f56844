"""Joint states -> the model's q vector: name mapping, merging and validation, without ROS.

The node feeds every ``sensor_msgs/JointState`` through :class:`JointStateMerger` as plain
lists; the mapping from names to indices is computed once per model. Policy (documented in the
README):

* Partial messages (arm and gripper from different publishers) are merged; for a joint named
  in several messages the latest accepted message wins.
* Names the robot does not have are ignored (reported once per name).
* A message is rejected whole, with a reason naming the field and value, when its names repeat,
  its name and position arrays differ in length, or a position of a robot joint is NaN / inf.
* Positions outside the joint limits are accepted (the robot is where it is) and reported.
* A stamp older than the last accepted one for the same joint is rejected (it would publish
  old data as new), unless it is more than ``reset_after`` seconds older: that is a clock
  reset (a simulation restart) and the history starts again.
"""

from dataclasses import dataclass, field
import math
from typing import Dict, List, Optional, Sequence

import numpy as np


@dataclass
class MergeResult:
    """Outcome of one message: accepted or not, with human-readable notes."""

    accepted: bool
    reason: str = ''
    updated: List[int] = field(default_factory=list)
    unknown: List[str] = field(default_factory=list)
    out_of_limits: List[str] = field(default_factory=list)
    clock_reset: bool = False
    #: whether the message sets a joint of the chain; its velocities of the chain's joints
    #: (n,), when it gives a finite one for each (update's ``velocities``), else None
    names_chain: bool = False
    chain_velocity: Optional[np.ndarray] = None


class JointStateMerger:
    """Keep the latest position of every joint of one robot, merged from JointState messages.

    Parameters
    ----------
    robot : Robot
    remap : dict, optional
        Incoming joint name -> the model's joint name (e.g. a prefixed driver's names).
    reset_after : float
        A stamp this many seconds older than the last one counts as a clock reset.

    """

    def __init__(self, robot, remap: Optional[Dict[str, str]] = None, reset_after=1.0,
                 tree=None):
        self.robot = robot
        self.reset_after = reset_after
        # the values merged: a URDF tree's variables (the chain's joints first), else the
        # chain's joints; a tree's mimic joints are known names that set nothing
        if tree is not None:
            self.names, self.lower, self.upper = tree.variables, tree.lower, tree.upper
            self.n_chain, ignored = tree.n_chain, set(tree.mimic)
        else:
            self.names, self.lower, self.upper = robot.joint_names, robot.lower, robot.upper
            self.n_chain, ignored = robot.n, set()
        remap = dict(remap or {})
        names = {n: i for i, n in enumerate(self.names)}
        for src, dst in remap.items():
            if dst not in names and dst not in ignored:
                raise ValueError(f'joint remap {src!r} -> {dst!r}: the robot has no joint '
                                 f'{dst!r} (joints: {", ".join(self.names)})')
        # incoming name -> index, computed once; remapped names shadow the model's own; a
        # mimic joint's entry is ignored (its leader decides), as robot_state_publisher does
        self._index = {n: i for n, i in names.items() if n not in remap.values()}
        self._index.update({src: names[dst] for src, dst in remap.items() if dst in names})
        self._ignored = (ignored - set(remap.values())) | {
            src for src, dst in remap.items() if dst in ignored}
        self.q = np.full(len(self.names), np.nan)
        self.stamps = np.full(len(self.names), -math.inf)
        # the name layout of the last valid message: publishers repeat theirs every time
        # (names, robot indices, message indices, unknown names, names a chain joint, the
        # message index of each chain joint or None)
        self._layout = (None, None, None, None, False, None)

    @property
    def complete(self):
        """True once every joint has a position."""
        return bool(np.isfinite(self.q).all())

    @property
    def missing(self):
        """Names of the joints that have no position yet."""
        return [self.names[i] for i in np.flatnonzero(~np.isfinite(self.q))]

    @property
    def chain_complete(self):
        """True once every joint of the chain has a position."""
        return bool(np.isfinite(self.q[:self.n_chain]).all())

    @property
    def chain_missing(self):
        """Names of the chain's joints that have no position yet."""
        return [self.names[i] for i in np.flatnonzero(~np.isfinite(self.q[:self.n_chain]))]

    def _map_names(self, names):
        """Return (robot indices, message indices, unknown names) or a rejecting MergeResult."""
        if names == self._layout[0]:
            return self._layout[1:]
        if not names:
            return MergeResult(False, 'empty JointState (no names)')
        if not self.names:
            return MergeResult(False, 'the robot has no movable joints (or no robot yet)')
        seen = set()
        for n in names:
            if n in seen:
                return MergeResult(False, f'joint name {n!r} appears twice in name')
            seen.add(n)
        idx, at, unknown = [], [], []
        for k, n in enumerate(names):
            i = self._index.get(n)
            if i is None:
                if n not in self._ignored:
                    unknown.append(n)
            else:
                idx.append(i)
                at.append(k)
        if not idx:
            return MergeResult(False, 'no joint of this robot in the message (names: '
                                      f'{", ".join(names[:8])})', unknown=unknown)
        idx, at = np.array(idx), np.array(at)
        on_chain = idx < self.n_chain
        order = None                      # message index of each chain joint, all named
        if len(set(idx[on_chain].tolist())) == self.n_chain:
            order = np.empty(self.n_chain, dtype=np.int64)
            order[idx[on_chain]] = at[on_chain]
            order = tuple(order.tolist())
        self._layout = (names, idx, at, unknown, bool(on_chain.any()), order)
        return self._layout[1:]

    def indices(self, names: Sequence[str]):
        """Return (robot indices, message indices, chain order) of a name list, else None.

        The chain order is the message index of each of the chain's joints when the list names
        them all (where :attr:`MergeResult.chain_velocity` reads the velocities), else None.
        """
        mapped = self._map_names(list(names))
        return None if isinstance(mapped, MergeResult) else (mapped[0], mapped[1], mapped[4])

    def _chain_velocity(self, order, names, velocities):
        """Return the chain's velocities (n,) of a message in chain order, or None."""
        if order is None or len(velocities) != len(names):
            return None
        try:
            v = [velocities[k] for k in order]          # a few values: no array ops
            if not all(map(math.isfinite, v)):
                return None
            return np.array(v, dtype=np.float64)
        except (TypeError, ValueError):
            return None

    def update(self, names: Sequence[str], positions: Sequence[float], stamp: float,
               velocities: Sequence[float] = ()):
        """Merge one message (stamp in seconds); return a :class:`MergeResult`.

        ``velocities``: the message's, for :attr:`MergeResult.chain_velocity`.
        """
        names = list(names)
        if len(positions) != len(names):
            return MergeResult(False, f'name has {len(names)} entries but position has '
                                      f'{len(positions)}')
        mapped = self._map_names(names)
        if isinstance(mapped, MergeResult):
            return mapped
        idx, at, unknown, names_chain, order = mapped
        try:
            vals = np.asarray(positions, dtype=np.float64)[at]
        except (TypeError, ValueError):
            vals = np.array([float(positions[k]) for k in at])
        bad = ~np.isfinite(vals)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            return MergeResult(False, f'position of joint {names[at[k]]!r} is {vals[k]}')
        last = self.stamps[idx].max()
        reset = False
        if stamp < last:
            if last - stamp <= self.reset_after:
                return MergeResult(False, f'stamp {stamp:.9f} is older than the last accepted '
                                          f'{last:.9f} for these joints', unknown=unknown)
            reset = True
            self.stamps[:] = -math.inf
        self.q[idx] = vals
        self.stamps[idx] = stamp
        lo, hi = self.lower[idx], self.upper[idx]
        out = []
        if ((vals < lo) | (vals > hi)).any():
            out = [f'{self.names[i]}={v:.6g}' for i, v in zip(idx, vals.tolist())
                   if not self.lower[i] <= v <= self.upper[i]]
        qd = self._chain_velocity(order, names, velocities) if len(velocities) else None
        return MergeResult(True, updated=idx.tolist(), unknown=unknown, out_of_limits=out,
                           clock_reset=reset, names_chain=names_chain, chain_velocity=qd)

    def off_chain(self, name: str) -> bool:
        """Whether an incoming name is a URDF tree's joint off the chain (or a mimic joint)."""
        i = self._index.get(name)
        return name in self._ignored if i is None else i >= self.n_chain

    def value_vector(self, names: Sequence[str], positions: Sequence[float], fallback):
        """Return ``fallback`` (a full value vector) with the given joints' positions set.

        Every name must be a joint of the tree (mimic joints are skipped: their leader
        decides). Raises ValueError naming the problem.
        """
        v = np.array(fallback, dtype=float)
        self._set_positions(v, names, positions, self._index.get, self.names)
        return v

    def _set_positions(self, v, names, positions, index, joints):
        """Write ``positions`` into ``v`` at ``index(name)``; mimic joints are skipped.

        ValueError for a length mismatch, a repeated or unknown name (listing ``joints``) or a
        value that is not finite.
        """
        names = list(names)
        if len(positions) != len(names):
            raise ValueError(f'name has {len(names)} entries but position has {len(positions)}')
        seen = set()
        for n, p in zip(names, positions):
            if n in seen:
                raise ValueError(f'joint name {n!r} appears twice')
            seen.add(n)
            i = index(n)
            if i is None:
                if n in self._ignored:
                    continue
                raise ValueError(f'unknown joint {n!r} (joints: {", ".join(joints)})')
            if not math.isfinite(float(p)):
                raise ValueError(f'position of joint {n!r} is {float(p)}')
            v[i] = float(p)

    def index_of(self, name: str) -> Optional[int]:
        """Return the chain joint index an incoming name maps to (remaps applied), or None."""
        i = self._index.get(name)
        return i if i is not None and i < self.n_chain else None

    def joint_vector(self, names: Sequence[str], positions: Sequence[float], fallback=None):
        """Return a full q from a (seed-like) name/position list, for service requests.

        Every robot joint must be given, unless ``fallback`` (a full q) supplies the missing
        ones. Raises ValueError naming the problem.
        """
        q = np.full(self.robot.n, np.nan) if fallback is None else np.array(fallback, float)
        self._set_positions(q, names, positions, self.index_of, self.robot.joint_names)
        missing = [self.robot.joint_names[i] for i in np.flatnonzero(~np.isfinite(q))]
        if missing:
            raise ValueError(f'no position for joint(s) {", ".join(missing)}')
        return q


def parse_remap(entries):
    """Parse ``['incoming:model', ...]`` into a dict; ValueError names a bad entry."""
    out = {}
    for e in entries or []:
        src, sep, dst = e.partition(':')
        if not sep or not src or not dst:
            raise ValueError(f"joint_name_remap entry {e!r} is not 'incoming_name:model_name'")
        out[src] = dst
    return out
