"""Inverse kinematics: pose error, result type and solvers (pure numpy / numba, no ROS)."""

from .numeric import solve_ik_numeric
from .pose_error import pose_error
from .result import IKResult, IKStatus, Prefer

__all__ = ['IKResult', 'IKStatus', 'Prefer', 'pose_error', 'solve_ik_numeric']
