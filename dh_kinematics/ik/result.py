"""The IK result type: success only when FK of the answer meets the tolerances."""

import enum
from typing import List

import numpy as np

from ..kernels import ik as _k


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
    COLLISION = 'collision'            # solutions exist, but every one collides (avoid.py)
    INVALID_REQUEST = 'invalid_request'


class Prefer(enum.Enum):
    """Which of several solutions to return (TRAC-IK's solve types)."""

    CLOSEST_TO_SEED = 0
    FARTHEST_FROM_LIMITS = 1
    MANIPULABILITY = 2


class IKResult(_k.IKResultBase):
    """Outcome of an IK call.

    ``IKResult(status, q, position_error, orientation_error, message='', solutions=(),
    within_limits=None, iterations=0, solver='')``. ``position_error`` is the distance
    |p_reached - p_target| in metres and ``orientation_error`` the angle of the residual
    rotation R_reached^T R_target in radians, both of ``q`` (the best attempt when the call
    failed). ``solutions`` lists every solution found (a closed form's all, ordered as asked),
    ``within_limits`` flags each; ``solution_array`` is the same as one (k, n) array.

    The fields live in the compiled base class, so that a closed form's one compiled call
    returns a finished result (``solutions`` is kept as that call's (k, n) array; the list is
    made on first use): no Python code runs per result or per solution on that path.
    """

    __slots__ = ()

    @property
    def success(self):
        """True exactly when status is SUCCESS."""
        return self.status is IKStatus.SUCCESS

    @property
    def solutions(self) -> List[np.ndarray]:
        """Every solution found, each an (n,) array (a list; [] when there are none)."""
        if type(self._solutions) is not list:
            self._solutions = list(self._solutions)
        return self._solutions

    @property
    def solution_array(self) -> np.ndarray:
        """The solutions as one (k, n) array (k = 0 when there are none)."""
        S = self._solutions
        if isinstance(S, np.ndarray):
            return S
        return np.array(S, dtype=float).reshape(len(S), len(self.q))

    def __reduce__(self):
        return (IKResult, (self.status, self.q, self.position_error, self.orientation_error,
                           self.message, self._solutions, self.within_limits, self.iterations,
                           self.solver))

    def __repr__(self):
        return (f'IKResult(status={self.status}, q={self.q!r}, '
                f'position_error={self.position_error!r}, '
                f'orientation_error={self.orientation_error!r}, message={self.message!r}, '
                f'solutions={len(self._solutions)}, within_limits={self.within_limits!r}, '
                f'iterations={self.iterations!r}, solver={self.solver!r})')


_k.set_ik_result(IKResult, IKStatus.SUCCESS, IKStatus.JOINT_LIMITS)
