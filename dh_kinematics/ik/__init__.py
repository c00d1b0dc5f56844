"""Inverse kinematics: pose error, result type and solvers (numpy and native kernels, no ROS)."""

from .batch import BatchIKResult, solve_ik_batch
from .general_6r import solve_ik_general_6r
from .numeric import solve_ik_numeric
from .pose_error import pose_error
from .result import IKResult, IKStatus, Prefer
from .route import structure
from .solve import solve_analytic, solve_closed_form, solve_ik

__all__ = ['BatchIKResult', 'IKResult', 'IKStatus', 'Prefer', 'pose_error', 'solve_analytic',
           'solve_closed_form', 'solve_ik', 'solve_ik_batch', 'solve_ik_general_6r',
           'solve_ik_numeric', 'structure']
