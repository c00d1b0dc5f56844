"""One IK entry point: the closed form where the structure allows, else the numerical solver."""

import time

import numpy as np

from .analytic import solve_analytic
from .numeric import (_score, _wrap_toward, DEFAULT_ORIENTATION_TOLERANCE,
                      DEFAULT_POSITION_TOLERANCE, solve_ik_numeric)
from .pose_error import pose_error
from .result import IKResult, IKStatus, Prefer
from ..kinematics import end_pose
from ..transforms.validation import as_array, check_transform


def solve_ik(robot, T_0_target, seed=None, timeout=0.05,
             position_tolerance=DEFAULT_POSITION_TOLERANCE,
             orientation_tolerance=DEFAULT_ORIENTATION_TOLERANCE, position_only=False,
             prefer=Prefer.CLOSEST_TO_SEED, rng=None):
    """Solve IK for the end frame; every analytic solution where the structure allows.

    With a closed form (:mod:`.analytic`) all of its solutions are returned in
    ``result.solutions`` (each checked with FK against the tolerances; revolute joints shifted
    by 2 pi toward the seed where the limits allow), ordered by ``prefer``, with
    ``within_limits`` flags; the answer ``q`` is the first one within the limits. Status
    JOINT_LIMITS when solutions exist but none is within the limits. Without a closed form, or
    when it finds nothing (a numerical edge), :func:`.numeric.solve_ik_numeric` runs with the
    remaining time. Arguments as there.
    """
    t0 = time.perf_counter()
    T = check_transform(T_0_target, 'target')
    seed_v = (robot.lower + robot.upper) / 2 if seed is None else robot.check_joint_vector(
        as_array(seed, 'seed', (robot.n,)), 'seed')
    kind, cands = solve_analytic(robot, T, seed_v)
    if kind is not None and cands:
        Q = np.array([_wrap_toward(robot, q, seed_v) for q in cands])
        _, ep, eo = pose_error(end_pose(robot, Q), np.broadcast_to(T, Q.shape[:1] + (4, 4)))
        good = (ep <= position_tolerance) & (position_only | (eo <= orientation_tolerance))
        sols, errs = [], []
        for q, e_p, e_o in zip(Q[good], ep[good], eo[good]):
            if all(np.abs(q - s).max() > 1e-9 for s in sols):
                sols.append(q)
                errs.append((float(e_p), float(e_o)))
        if sols:
            order = sorted(range(len(sols)), key=lambda i: _score(robot, sols[i], seed_v, prefer))
            sols = [sols[i] for i in order]
            errs = [errs[i] for i in order]
            inside = [bool(robot.within_limits(s)) for s in sols]
            solver = f'analytic:{kind}'
            if any(inside):
                i = inside.index(True)
                return IKResult(IKStatus.SUCCESS, sols[i], *errs[i], 'solved',
                                solutions=sols, within_limits=inside, solver=solver)
            return IKResult(IKStatus.JOINT_LIMITS, sols[0], *errs[0],
                            f'{len(sols)} solution(s), none within the joint limits',
                            solutions=sols, within_limits=inside, solver=solver)
    remaining = max(timeout - (time.perf_counter() - t0), 1e-6)
    return solve_ik_numeric(robot, T, seed=seed_v, timeout=remaining,
                            position_tolerance=position_tolerance,
                            orientation_tolerance=orientation_tolerance,
                            position_only=position_only, prefer=prefer, rng=rng)
