"""Kinematic calibration: the arm's real geometry from measured marker poses (no ROS).

:mod:`.model` (the arm in axis form and its error parameters), :mod:`.fit` (registration,
identifiable parameters, the robust fit, the report).
"""

from .fit import calibrate, Calibration, held_out_rms
from .model import Arm, ErrorModel, nominal_arm

__all__ = ['Arm', 'Calibration', 'calibrate', 'ErrorModel', 'held_out_rms', 'nominal_arm']
