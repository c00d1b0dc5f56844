"""The IK result type: success only when FK of the answer meets the tolerances."""

from dataclasses import dataclass, field
import enum
from typing import List

import numpy as np


#: Defaults of every IK entry point (and of the node's parameters): seconds, metres, radians.
DEFAULT_TIMEOUT = 0.05
DEFAULT_POSITION_TOLERANCE = 1e-6
DEFAULT_ORIENTATION_TOLERANCE = 1e-6


class IKStatus(enum.Enum):
    """Named outcomes; the ROS layer maps them to KinematicsErrorCode values."""

    SUCCESS = 'success'
    NO_SOLUTION = 'no_solution'        # unreachable: no joint vector meets the tolerances
    TIMED_OUT = 'timed_out'            # the time budget ran out first
    JOINT_LIMITS = 'joint_limits'      # solutions exist, but none within the joint limits
    INVALID_REQUEST = 'invalid_request'


class Prefer(enum.Enum):
    """Which of several solutions to return (TRAC-IK's solve types)."""

    CLOSEST_TO_SEED = 0
    FARTHEST_FROM_LIMITS = 1
    MANIPULABILITY = 2


@dataclass(slots=True)
class IKResult:
    """Outcome of an IK call.

    ``position_error`` is the distance |p_reached - p_target| in metres and
    ``orientation_error`` the angle of the residual rotation R_reached^T R_target in radians,
    both of ``q`` (the best attempt when the call failed).
    """

    status: IKStatus
    q: np.ndarray
    position_error: float
    orientation_error: float
    message: str = ''
    solutions: List[np.ndarray] = field(default_factory=list)
    within_limits: List[bool] = field(default_factory=list)
    iterations: int = 0
    solver: str = ''

    @property
    def success(self):
        """True exactly when status is SUCCESS."""
        return self.status is IKStatus.SUCCESS
