"""Numerical IK for any serial chain: Levenberg-Marquardt with joint limits and restarts.

Each iteration solves (J^T W J + lambda_0 E I) dq = J^T W e for the geometric Jacobian J, the
pose error e (:func:`~dh_kinematics.ik.pose_error.pose_error`) and E = e^T W e / 2 (damping
proportional to the error, Chan & Lawrence 1988, as roboticstoolbox's ``ik_LM``): far from
the target it is a short gradient-like step, near it a Gauss-Newton step, so an attempt
converges in ~10 iterations or fails fast. Revolute joints are unbounded during the
iterations and shifted by 2 pi into the limits afterwards (nearest the seed); prismatic
joints are clipped. An attempt that does not converge within ``max_iterations``, or lands
outside the limits, is followed by one from a random configuration within the limits
(reproducible: attempt k always starts from the same point). Everything per attempt is
compiled (``native/ik/numeric.hpp``); Python only checks the arguments, the clock and the result.
"""

import math
import time

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from .result import (DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_POSITION_TOLERANCE,
                     DEFAULT_TIMEOUT, IKResult, IKStatus, Prefer)
from ..kernels import ik as _k
from ..kinematics import manipulability
from ..robot import Robot
from ..transforms.validation import as_array, check_transform

#: Most solutions kept by the solve types that search until the deadline (the best ones).
MAX_SOLUTIONS = 32


def seed_vector(robot, seed):
    """Return the checked seed (n,); the middle of the joint limits when None."""
    if seed is None:
        return robot.q_mid
    if type(seed) is not np.ndarray:
        seed = as_array(seed, 'seed', (robot.n,))
    return robot.check_joint_vector(seed, 'seed')


def check_positive(**values):
    """Raise ValueError naming the first argument that is not a positive finite number."""
    for name, v in values.items():
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f'{name}: must be a positive finite number, got {v!r}')


def _score(robot, q, seed, prefer):
    if prefer is Prefer.MANIPULABILITY:
        return -float(manipulability(robot, q))
    return _k.solution_score(q, seed, robot.lower, robot.upper,
                             prefer is Prefer.FARTHEST_FROM_LIMITS)


def solve_ik_numeric(robot: Robot, T_0_target: ArrayLike, seed: Optional[ArrayLike] = None,
                     timeout: float = DEFAULT_TIMEOUT,
                     position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
                     orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
                     position_only: bool = False, orientation_weight: float = 1.0,
                     prefer: Prefer = Prefer.CLOSEST_TO_SEED, max_iterations: int = 30,
                     max_attempts: int = 200,
                     rng: Optional[np.random.Generator] = None) -> IKResult:
    """Solve IK for the end frame (tool, or frame n) reaching ``T_0_target`` (base frame).

    Parameters
    ----------
    robot : Robot
    T_0_target : array_like (4, 4)
        Target pose of the end frame in frame 0.
    seed : array_like (n,), optional
        Start and reference configuration; default: the middle of the joint limits.
    timeout : float
        Wall-clock budget in seconds.
    position_tolerance : float
        Largest accepted |p_reached - p_target| in metres (> 0).
    orientation_tolerance : float
        Largest accepted angle of R_reached^T R_target in radians (> 0); ignored when
        ``position_only``.
    position_only : bool
        Reach the position only (arms with fewer than 6 joints, pointing tasks).
    orientation_weight : float
        Weight of the orientation rows relative to position (metres per radian).
    prefer : Prefer
        CLOSEST_TO_SEED returns the first solution (searched from the seed outwards); the other
        two keep searching until ``timeout`` and return the best solution found (with up to
        :data:`MAX_SOLUTIONS` distinct ones, best first, in ``solutions``).
    max_iterations, max_attempts : int
        Per-attempt iteration cap and number of starts (seed + random restarts).
    rng : numpy Generator, optional
        Draws the seed of the random restarts; default: a fixed seed (repeatable results).

    Returns
    -------
    IKResult

    """
    t0 = time.perf_counter()
    T = np.ascontiguousarray(check_transform(T_0_target, 'target'))
    check_positive(position_tolerance=position_tolerance,
                   orientation_tolerance=orientation_tolerance, timeout=timeout,
                   orientation_weight=orientation_weight)
    lo, hi = robot.lower, robot.upper
    seed = seed_vector(robot, seed)
    deadline = t0 + timeout
    w6 = np.ones(6)
    w6[3:] = 0.0 if position_only else orientation_weight ** 2
    tol_p, tol_o = float(position_tolerance), float(orientation_tolerance)
    options = _k.LMOptions(lo, hi, w6, tol_p, tol_o, position_only, max_iterations)

    dist = math.sqrt(T[0, 3] ** 2 + T[1, 3] ** 2 + T[2, 3] ** 2)
    if dist > robot.reach * (1 + 1e-9) + tol_p:
        q = np.clip(seed, lo, hi)
        ep, eo = _k.end_error(q, robot.kernel_pack, T)
        return IKResult(IKStatus.NO_SOLUTION, q, ep, eo, f'target is {dist:.6g} m from the base '
                        f'origin, beyond the reach bound {robot.reach:.6g} m',
                        solver='numeric:lm')

    rs_base = 0 if rng is None else int(rng.integers(2 ** 32))
    best = (math.inf, seed, math.inf, math.inf)     # (cost, q, ep, eo)
    found = []
    iters, k, chunk = 0, 0, 4
    timed_out = False
    # CLOSEST_TO_SEED stops at the first solution or after max_attempts; the other solve
    # types keep collecting solutions until the deadline (TRAC-IK's Distance vs Manip modes).
    # Attempts run in compiled chunks; the chunk grows while half the remaining time allows.
    attempts = max_attempts if prefer is Prefer.CLOSEST_TO_SEED else 2 ** 62
    while k < attempts:
        t1 = time.perf_counter()
        last = min(k + chunk, attempts)
        q, ep, eo, it, nxt, ok_ = _k.lm_solve(seed, robot.kernel_pack, T, options, k, last,
                                              rs_base)
        iters += it
        now = time.perf_counter()
        per_attempt = (now - t1) / (nxt - k)
        k = nxt
        if ok_:
            if prefer is Prefer.CLOSEST_TO_SEED:
                found.append((0.0, q))
                break
            # scored now, within the budget, and only the best distinct ones are kept, so
            # that nothing after the deadline grows with the number of solutions found
            if all(np.abs(q - s).max() > 1e-6 for _, s in found):
                found.append((_score(robot, q, seed, prefer), q))
                if len(found) > 2 * MAX_SOLUTIONS:
                    found = sorted(found, key=lambda e: e[0])[:MAX_SOLUTIONS]
        else:
            cost = ep * ep + (0.0 if position_only else (orientation_weight * eo) ** 2)
            if cost < best[0]:
                best = (cost, q, ep, eo)
        if now > deadline:
            timed_out = not found or prefer is Prefer.CLOSEST_TO_SEED
            break
        chunk = int(min(64, max(1, 0.5 * (deadline - now) / per_attempt)))
    if found:
        # each answer was shifted into the limits and checked with FK inside lm_solve; the
        # reported residual is computed again here, and a success must meet the tolerances
        found = [s for _, s in sorted(found, key=lambda e: e[0])[:MAX_SOLUTIONS]]
        q = found[0]
        ep, eo = _k.end_error(q, robot.kernel_pack, T)
        if ep <= tol_p and (position_only or eo <= tol_o):
            return IKResult(IKStatus.SUCCESS, q, ep, eo, 'solved', solutions=found,
                            within_limits=[True] * len(found), iterations=iters,
                            solver='numeric:lm')
    _, q, ep, eo = best
    if not math.isfinite(ep + eo):
        ep, eo = _k.end_error(q, robot.kernel_pack, T)
    status = IKStatus.TIMED_OUT if timed_out else IKStatus.NO_SOLUTION
    what = 'timed out' if timed_out else f'no solution in {k} attempts'
    return IKResult(status, q, ep, eo, f'{what} after {time.perf_counter() - t0:.4g} s; best '
                    f'residual {ep:.3g} m, {eo:.3g} rad', iterations=iters, solver='numeric:lm')
