"""Inverse kinematics: pose error, result type and solvers (pure numpy / numba, no ROS)."""

from .analytic import solve_analytic, structure
from .numeric import solve_ik_numeric
from .pose_error import pose_error
from .result import IKResult, IKStatus, Prefer
from .solve import solve_ik

__all__ = ['IKResult', 'IKStatus', 'Prefer', 'pose_error', 'solve_analytic', 'solve_ik',
           'solve_ik_numeric', 'structure']
