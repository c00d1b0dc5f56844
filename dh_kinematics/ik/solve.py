"""One IK entry point: the closed form where the structure allows, else the numerical solver."""

import time

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from . import _analytic_kernels as _ak
from .analytic import family, structure
from .numeric import _score, check_positive, seed_vector, solve_ik_numeric
from .pose_error import pose_error
from .result import (DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_POSITION_TOLERANCE,
                     DEFAULT_TIMEOUT, IKResult, IKStatus, Prefer)
from ..kinematics import end_pose
from ..robot import Robot
from ..transforms.validation import check_transform


def warm_up(robot: Robot) -> None:
    """Run every path of single-target IK once, so that no request is the first.

    The kernels are compiled at install time; what a first call still pays is Python's own
    first pass (enum members, caches) and the CPU caches, well under a millisecond.
    """
    q = robot.q_home
    T = end_pose(robot, q)
    for prefer in Prefer:
        solve_ik(robot, T, seed=q, timeout=0.01, prefer=prefer)
        solve_ik_numeric(robot, T, seed=q, timeout=0.01, prefer=prefer)
    pose_error(T, T)


def warm_up_closed_form(robot: Robot) -> None:
    """Run :func:`solve_closed_form` once on every path (for the node's own use)."""
    q = robot.q_home
    T = end_pose(robot, q)
    for prefer in Prefer:
        solve_closed_form(robot, T, seed=q, prefer=prefer)


def solve_closed_form(robot: Robot, T_0_target: ArrayLike, seed: Optional[ArrayLike] = None,
                      position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
                      orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
                      position_only: bool = False,
                      prefer: Prefer = Prefer.CLOSEST_TO_SEED) -> Optional[IKResult]:
    """Solve by the robot's closed form alone; None when it has none or it finds nothing.

    Takes microseconds and no timeout: the part of :func:`solve_ik` that a caller can run
    where a numerical search must not (the node's own process). Arguments as there.
    """
    kind = structure(robot)
    if kind is None:
        return None
    T = np.ascontiguousarray(check_transform(T_0_target, 'target'))
    seed_v = seed_vector(robot, seed)
    check_positive(position_tolerance=position_tolerance,
                   orientation_tolerance=orientation_tolerance)
    Q, ep, eo, inside = _ak.solutions(family(kind).code, robot.kernel_pack, T, seed_v,
                                      robot.lower, robot.upper, float(position_tolerance),
                                      float(orientation_tolerance), bool(position_only),
                                      prefer is Prefer.FARTHEST_FROM_LIMITS)
    if not len(Q):
        return None
    if prefer is Prefer.MANIPULABILITY:
        order = np.argsort([_score(robot, q, seed_v, prefer) for q in Q], kind='stable')
        Q, ep, eo, inside = Q[order], ep[order], eo[order], inside[order]
    sols, flags, solver = list(Q), inside.tolist(), 'analytic:' + kind
    if True in flags:
        i = flags.index(True)
        return IKResult(IKStatus.SUCCESS, Q[i], float(ep[i]), float(eo[i]), 'solved',
                        solutions=sols, within_limits=flags, solver=solver)
    return IKResult(IKStatus.JOINT_LIMITS, Q[0], float(ep[0]), float(eo[0]),
                    f'{len(sols)} solution(s), none within the joint limits',
                    solutions=sols, within_limits=flags, solver=solver)


def solve_ik(robot: Robot, T_0_target: ArrayLike, seed: Optional[ArrayLike] = None,
             timeout: float = DEFAULT_TIMEOUT,
             position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
             orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
             position_only: bool = False, prefer: Prefer = Prefer.CLOSEST_TO_SEED,
             rng: Optional[np.random.Generator] = None) -> IKResult:
    """Solve IK for the end frame; every analytic solution where the structure allows.

    With a closed form (:mod:`.analytic`) all of its solutions are returned in
    ``result.solutions`` (each checked with FK against the tolerances; revolute joints shifted
    by 2 pi into the limits, nearest the seed), ordered by ``prefer``, with ``within_limits``
    flags; the answer ``q`` is the first one within the limits. Status JOINT_LIMITS when
    solutions exist but none is within the limits. Without a closed form, or when it finds
    nothing (a numerical edge), :func:`.numeric.solve_ik_numeric` runs with the remaining
    time. Arguments as there.
    """
    t0 = time.perf_counter()
    check_positive(timeout=timeout)
    res = solve_closed_form(robot, T_0_target, seed, position_tolerance, orientation_tolerance,
                            position_only, prefer)
    if res is not None:
        return res
    remaining = max(timeout - (time.perf_counter() - t0), 1e-6)
    return solve_ik_numeric(robot, T_0_target, seed=seed, timeout=remaining,
                            position_tolerance=position_tolerance,
                            orientation_tolerance=orientation_tolerance,
                            position_only=position_only, prefer=prefer, rng=rng)
