"""The robot's links where its collision shapes hang: every URDF link's pose for joint values.

Poses are in the URDF's root link (MoveIt's planning frame), chained from the root through
every movable and fixed joint of the :class:`~dh_kinematics.tree.Tree` with the /tf rows the
node publishes, in one compiled call (``native/stream.hpp`` link_poses).
"""

from typing import Dict, Optional

import numpy as np

from ..kernels import stream as _stream
from ..outputs import home_values, output_layout


class LinkPoses:
    """Every link of a URDF description and its pose T_root_link for the tree's values.

    Attributes
    ----------
    root : str
    links : tuple of str
        Every link reachable from the root, parents before children.
    n_values : int
        Length of a values vector (the chain's joints, the tree's other variables, mimic
        joints: :attr:`~dh_kinematics.tree.Tree.values`).

    """

    def __init__(self, description):
        tree = description.tree
        if tree is None:
            raise ValueError(f'{description.source}: a DH table from YAML has no links to '
                             'collide (collision geometry comes from a URDF)')
        self.description, self.tree = description, tree
        self.layout = output_layout(description.robot, '', description.frames, tree,
                                    dh_frames=False)
        self.root = tree.root
        children: Dict[str, list] = {}
        for k, (parent, child) in enumerate(self.layout.tf):
            children.setdefault(parent, []).append((child, k, None))
        for parent, child, T in self.layout.static:
            children.setdefault(parent, []).append((child, -1, np.asarray(T, dtype=float)))
        order, todo = [self.root], [self.root]
        index = {self.root: 0}
        parent, row, fixed = [0], [-1], [np.eye(4)]
        while todo:
            up = todo.pop(0)
            for child, k, T in children.get(up, ()):
                if child not in index:
                    index[child] = len(order)
                    order.append(child)
                    parent.append(index[up])
                    row.append(k)
                    fixed.append(np.eye(4) if T is None else T)
                    todo.append(child)
        self.links, self.index = tuple(order), index
        self.parent = np.array(parent, dtype=np.int64)
        self._args = self.layout.kernel_args + (self.parent, np.array(row, dtype=np.int64),
                                                np.ascontiguousarray(fixed, dtype=float))
        self.n_values = self.layout.n_values
        self.home = home_values(self.layout)

    def values_for(self, q, rest: Optional[np.ndarray] = None) -> np.ndarray:
        """Return a values vector: the chain's joints ``q`` over ``rest`` (default: home)."""
        v = np.array(self.home if rest is None else rest, dtype=float)
        q = np.asarray(q, dtype=float)
        v[:len(q)] = q
        return self.tree.derive_mimic(v, range(len(q)))

    def poses(self, values) -> np.ndarray:
        """Return T_root_link (L, 4, 4) of every link of :attr:`links` for ``values``."""
        values = np.asarray(values, dtype=float)
        if values.shape != (self.n_values,) or not np.isfinite(values).all():
            raise ValueError(f'joint values: expected {self.n_values} finite values '
                             f'({", ".join(self.tree.values)}), got {values.tolist()}')
        return _stream.link_poses(values, *self._args)
