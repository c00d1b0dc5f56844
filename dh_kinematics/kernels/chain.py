"""The chain area of the native extension (``native/bind/bind_chain.cpp``) and its model's layout.

``native/chain.hpp`` has A_i of eq. 3.10, the FK product and the geometric Jacobian;
:mod:`dh_kinematics.kinematics` is the checked, documented interface to them. They read a
model from one array, ``Robot.kernel_pack``: n rows of :data:`ROW_SIZE` DH values (a,
cos alpha, sin alpha, d, theta offset, prismatic flag in column :data:`PRISMATIC_COLUMN`),
the 4 x 4 tool transform, then the flags modified and has_tool. Only :func:`pack` and the
helpers below (and ``Model`` in ``chain.hpp``) read its offsets. :data:`TOLERANCES` is
``native/tolerances.hpp``'s table, name -> value: the one definition of every tolerance
(``dh_kinematics.geometry`` takes its names from it).
"""

import numpy as np

from .._native import (first_bad, forward_kinematics, jacobian, link_transforms, num_threads,
                       PRISMATIC_COLUMN, ROW_SIZE, TOLERANCES, TOOL_SIZE)

__all__ = ['PRISMATIC_COLUMN', 'ROW_SIZE', 'TOLERANCES', 'TOOL_SIZE', 'first_bad',
           'forward_kinematics',
           'has_tool_at', 'is_prismatic_at', 'jacobian', 'link_transforms', 'n_frames',
           'num_threads', 'pack']


def pack(params, modified, T_tool, has_tool):
    """Pack a model's kernel arguments into one flat array (one argument = cheaper calls).

    Layout: the (n, ROW_SIZE) DH rows, the 4 x 4 tool transform, then the flags modified,
    has_tool.
    """
    return np.concatenate([params.ravel(), T_tool.ravel(),
                           [1.0 if modified else 0.0, 1.0 if has_tool else 0.0]])


def n_frames(n, has_tool):
    """Return how many frames FK gives: T_0^0 .. T_n^0, plus the tool frame if there is one."""
    return n + 1 + (1 if has_tool else 0)


def is_prismatic_at(packed, i):
    """Whether joint i (0-based) of a packed model is prismatic."""
    return bool(packed[ROW_SIZE * i + PRISMATIC_COLUMN] != 0.0)


def has_tool_at(packed, n):
    """Whether a packed model of n joints has a tool transform."""
    return bool(packed[ROW_SIZE * n + TOOL_SIZE + 1] != 0.0)
