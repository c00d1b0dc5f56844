"""The joint axes at q = 0, whatever the table's convention: the chain in axis form.

The closed forms' recognizers (:mod:`.ik.families`) and the calibration's arm
(:mod:`.calibration.model`) read a robot this way: joint i's unit direction h_i through the
point r_i, in frame 0, at q = 0.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .kinematics import end_pose, forward_kinematics
from .robot import Robot


@dataclass(frozen=True)
class Axes:
    """The joint axes at q = 0 in frame 0: unit directions h (n, 3), points r (n, 3) on them.

    ``end``: the end frame's origin (tool included) at that configuration, (3,).
    """

    h: np.ndarray
    r: np.ndarray
    kinds: str
    end: Optional[np.ndarray] = None


def axes_at_zero(robot: Robot, held: Optional[int] = None, value: float = 0.0) -> Axes:
    """Return the joint axes at q = 0: z_{i-1} through o_{i-1} (standard), z_i through o_i.

    With ``held``: the axes of the other joints where joint ``held`` has ``value`` (the chain
    they form with that joint fixed, as in ``native/ik/axes.hpp``'s ``chain_of``).
    """
    q = np.zeros(robot.n)
    if held is not None:
        q[held] = value
    F = forward_kinematics(robot, q)
    off = 1 if robot.modified else 0
    idx = [i + off for i in range(robot.n) if i != held]
    kinds = [j for i, j in enumerate(robot.joints) if i != held]
    return Axes(F[idx, :3, 2], F[idx, :3, 3],
                ''.join('P' if j.is_prismatic else 'R' for j in kinds), end_pose(robot, q)[:3, 3])


def axes(robot: Robot) -> Axes:
    """Return :func:`axes_at_zero` of ``robot``, once per robot object (the model is immutable)."""
    try:
        return robot.__dict__['_axes_at_zero']
    except KeyError:
        ax = robot.__dict__['_axes_at_zero'] = axes_at_zero(robot)
        return ax
