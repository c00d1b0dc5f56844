"""What a robot streams, and its values for q: the one layout of /tf and the poses (no ROS).

The node publishes, for every joint state, three outputs whose layout depends only on the
robot and the frame prefix:

* ``/tf``: per joint i the link transform A_i = T_i^{i-1} (eq. 3.10) from frame i-1 to frame
  i and, under the standard convention, the joint's URDF motion link ``<frame_i>_joint``
  (A_i F_i^-1, :func:`~dh_kinematics.kinematics.fixed_link_factors`);
* ``~/poses``: T_1^0 .. T_n^0 and the tool frame (eq. 3.3) in the base frame;
* ``~/end_effector_pose``: the last of them;

plus the fixed frames for ``/tf_static``. :func:`output_layout` says which; :func:`output_values`
computes all values in one compiled call. Writers (ROS messages, pre-serialized bytes) only
copy these values into place.
"""

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from . import _kernels
from .kinematics import fixed_link_factors
from .robot import Robot
from .urdf import joint_link_name

#: Columns of a value row: position, then the unit quaternion (REP 103 order, w >= 0).
VALUE_COLUMNS = ('x', 'y', 'z', 'qx', 'qy', 'qz', 'qw')


@dataclass(frozen=True)
class OutputLayout:
    """The streamed outputs of one robot with one frame prefix.

    Attributes
    ----------
    robot : Robot
    prefix : str
    base : str
        Prefixed frame 0: the frame of ``~/poses`` and ``~/end_effector_pose``.
    tf : tuple of (parent, child)
        The ``/tf`` transforms, in order (prefixed names).
    tf_joint : ndarray (k,)
        Index of the joint each ``/tf`` transform depends on (it can be published as soon as
        that joint is known).
    poses : tuple of str
        Prefixed frames of ``~/poses``: frame 1 .. n, then the tool; the last is the end frame.
    static : tuple of (parent, child, T (4, 4))
        Fixed frames for ``/tf_static``: world -> base, frame n -> tool (where the robot has
        them).
    F_inv : ndarray (n, 4, 4)
        F_i^-1 per joint (standard DH; zeros and unused under the modified convention).

    """

    robot: Robot
    prefix: str
    base: str
    tf: Tuple[Tuple[str, str], ...]
    tf_joint: np.ndarray
    poses: Tuple[str, ...]
    static: Tuple[Tuple[str, str, np.ndarray], ...]
    F_inv: np.ndarray

    @property
    def motion(self) -> bool:
        """True when /tf carries the URDF motion link of every joint (standard DH)."""
        return not self.robot.modified

    @property
    def world(self) -> Optional[str]:
        """Prefixed world frame, if the robot has a base transform."""
        return self.prefix + self.robot.world_frame if self.robot.T_world_base is not None \
            else None


def output_layout(robot: Robot, prefix: str = '') -> OutputLayout:
    """Return the layout of everything ``robot`` streams, frame names prefixed by ``prefix``."""
    names = tuple(prefix + f for f in robot.frame_names)
    tf, tf_joint = [], []
    F_inv = np.zeros((robot.n, 4, 4))
    if not robot.modified:
        F = fixed_link_factors(robot)
        # F_i^-1 = Rot_{x,-alpha} Trans_{x,-a} (eq. 2.64), written with the same cos and sin
        F_inv = np.transpose(F, (0, 2, 1)).copy()
        F_inv[:, 3, :3] = 0.0
        F_inv[:, :3, 3] = -np.einsum('kji,kj->ki', F[:, :3, :3], F[:, :3, 3])
    for i in range(robot.n):
        tf.append((names[i], names[i + 1]))
        tf_joint.append(i)
        if not robot.modified:
            tf.append((names[i], prefix + joint_link_name(robot, i + 1)))
            tf_joint.append(i)
    static = []
    if robot.T_world_base is not None:
        static.append((prefix + robot.world_frame, names[0], robot.T_world_base))
    if robot.T_n_tool is not None:
        static.append((names[robot.n], names[robot.n + 1], robot.T_n_tool))
    F_inv.setflags(write=False)
    joints = np.array(tf_joint, dtype=np.int64)
    joints.setflags(write=False)
    return OutputLayout(robot, prefix, names[0], tuple(tf), joints, names[1:], tuple(static),
                        F_inv)


def output_values(layout: OutputLayout, q: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
    """Return the values of the layout's outputs for q (n,): (tf (k, 7), poses (m, 7)).

    Rows are :data:`VALUE_COLUMNS`. ``q`` must be complete and finite (the caller knows
    which joints are missing: a /tf row depends only on the joint ``layout.tf_joint`` names,
    so the rows of known joints are right for any value of the unknown ones).
    """
    q = np.ascontiguousarray(q, dtype=np.float64)
    return _kernels.stream_values(q, layout.robot.kernel_pack, layout.F_inv, layout.motion)


def warm_up(layout: OutputLayout) -> None:
    """Load (or compile) the output kernel now, not on the first joint state."""
    output_values(layout, layout.robot.q_home)
