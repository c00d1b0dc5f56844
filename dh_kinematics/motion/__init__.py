"""Cartesian motion: straight-line paths in the tool frame and their joint solutions (no ROS)."""

from .interpolate import cartesian_steps, CartesianSteps, MAX_PATH_STEPS
from .path import PathResult, solve_ik_path
from .timing import path_timing, Timing

__all__ = ['CartesianSteps', 'MAX_PATH_STEPS', 'PathResult', 'Timing', 'cartesian_steps',
           'path_timing', 'solve_ik_path']
