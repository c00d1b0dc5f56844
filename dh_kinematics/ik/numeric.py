"""Numerical IK for any serial chain: Levenberg-Marquardt with joint limits and restarts.

Each iteration solves (J^T W J + lambda I) dq = J^T W e for the geometric Jacobian J and the
pose error e (:func:`~dh_kinematics.ik.pose_error.pose_error`), clips q + dq into the joint
limits and adapts lambda (accept and halve it when the error drops, else grow it tenfold).
When an attempt stalls it restarts from a random configuration within the limits (seeded).
"""

import math
import time

import numpy as np

from . import _kernels as _k
from .pose_error import pose_error
from .result import IKResult, IKStatus, Prefer
from ..kinematics import end_pose, manipulability
from ..transforms.validation import as_array, check_transform

DEFAULT_POSITION_TOLERANCE = 1e-6
DEFAULT_ORIENTATION_TOLERANCE = 1e-6


def warm_up(robot):
    """Load (or compile) every kernel the solver uses, so no request pays for it."""
    q = np.clip(np.zeros(robot.n), robot.lower, robot.upper)
    solve_ik_numeric(robot, end_pose(robot, q), seed=q, timeout=1.0)


def reach_bound(robot):
    """Upper bound of the distance from o_0 to the end frame's origin, metres."""
    r = 0.0
    for j in robot.joints:
        d = max(abs(j.d), abs(j.d + j.lower), abs(j.d + j.upper)) if j.is_prismatic else abs(j.d)
        r += math.hypot(j.a, d)
    if robot.T_n_tool is not None:
        r += float(np.linalg.norm(robot.T_n_tool[:3, 3]))
    return r


def _wrap_toward(robot, q, seed):
    """Shift revolute joints by multiples of 2 pi toward the seed, staying within limits."""
    q = q.copy()
    for i, j in enumerate(robot.joints):
        if j.is_prismatic:
            continue
        k = np.round((seed[i] - q[i]) / (2 * np.pi))
        cand = q[i] + 2 * np.pi * k
        if j.lower <= cand <= j.upper:
            q[i] = cand
        while q[i] > j.upper:
            q[i] -= 2 * np.pi
        while q[i] < j.lower:
            q[i] += 2 * np.pi
    return q


def _score(robot, q, seed, prefer):
    if prefer is Prefer.CLOSEST_TO_SEED:
        return float(np.sum((q - seed) ** 2))
    if prefer is Prefer.FARTHEST_FROM_LIMITS:
        span = np.maximum(robot.upper - robot.lower, 1e-12)
        return -float(np.min(np.minimum(q - robot.lower, robot.upper - q) / span))
    return -float(manipulability(robot, q))


def solve_ik_numeric(robot, T_0_target, seed=None, timeout=0.05,
                     position_tolerance=DEFAULT_POSITION_TOLERANCE,
                     orientation_tolerance=DEFAULT_ORIENTATION_TOLERANCE,
                     position_only=False, orientation_weight=1.0, prefer=Prefer.CLOSEST_TO_SEED,
                     max_iterations=100, max_attempts=200, rng=None):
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
        two keep searching until ``timeout`` and return the best solution found.
    max_iterations, max_attempts : int
        Per-attempt iteration cap and number of starts (seed + random restarts).
    rng : numpy Generator, optional
        Source of random restarts (seeded default for repeatable results).

    Returns
    -------
    IKResult

    """
    t0 = time.perf_counter()
    T = check_transform(T_0_target, 'target')
    for name, v in (('position_tolerance', position_tolerance),
                    ('orientation_tolerance', orientation_tolerance),
                    ('timeout', timeout), ('orientation_weight', orientation_weight)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f'{name}: must be a positive finite number, got {v!r}')
    lo, hi = robot.lower, robot.upper
    seed = (lo + hi) / 2 if seed is None else robot.check_joint_vector(
        as_array(seed, 'seed', (robot.n,)), 'seed')
    rng = np.random.default_rng(0) if rng is None else rng
    deadline = t0 + timeout
    w6 = np.ones(6)
    w6[3:] = 0.0 if position_only else orientation_weight ** 2
    tol_p, tol_o = float(position_tolerance), float(orientation_tolerance)

    def errors(q):
        _, ep, eo = pose_error(end_pose(robot, q), T)
        return float(ep), float(eo)

    def ok(ep, eo):
        return ep <= position_tolerance and (position_only or eo <= orientation_tolerance)

    dist, reach = float(np.linalg.norm(T[:3, 3])), reach_bound(robot)
    if dist > reach * (1 + 1e-9) + position_tolerance:
        q = np.clip(seed, lo, hi)
        ep, eo = errors(q)
        return IKResult(IKStatus.NO_SOLUTION, q, ep, eo, f'target is {dist:.6g} m from the base '
                        f'origin, beyond the reach bound {reach:.6g} m',
                        solver='numeric:lm')

    T = np.ascontiguousarray(T)
    best = (math.inf, None, math.inf, math.inf)     # (cost, q, ep, eo)
    found = []
    iters = 0
    timed_out = False
    # CLOSEST_TO_SEED stops at the first solution or after max_attempts; the other solve
    # types keep collecting solutions until the deadline (TRAC-IK's Distance vs Manip modes)
    attempts = max_attempts if prefer is Prefer.CLOSEST_TO_SEED else 2 ** 62
    for attempt in range(attempts):
        q0 = np.clip(seed if attempt == 0 else rng.uniform(lo, hi), lo, hi)
        q, ep, eo, it, ok_ = _k.lm_attempt(q0, robot.kernel_pack, T, lo, hi, w6, tol_p, tol_o,
                                           position_only, max_iterations)
        iters += it
        cost = ep * ep + (0.0 if position_only else (orientation_weight * eo) ** 2)
        if cost < best[0]:
            best = (cost, q, ep, eo)
        if ok_:
            found.append(_wrap_toward(robot, q, seed))
            if prefer is Prefer.CLOSEST_TO_SEED:
                break
        if time.perf_counter() > deadline:
            timed_out = not found or prefer is Prefer.CLOSEST_TO_SEED
            break
    if found:
        found.sort(key=lambda s: _score(robot, s, seed, prefer))
        q = found[0]
        # never lie: the answer is re-checked with FK before it is called a success
        ep, eo = errors(q)
        if ok(ep, eo) and robot.within_limits(q):
            return IKResult(IKStatus.SUCCESS, q, ep, eo, 'solved', solutions=found,
                            within_limits=[bool(robot.within_limits(s)) for s in found],
                            iterations=iters, solver='numeric:lm')
    _, q, ep, eo = best
    status = IKStatus.TIMED_OUT if timed_out else IKStatus.NO_SOLUTION
    what = 'timed out' if timed_out else f'no solution in {max_attempts} attempts'
    return IKResult(status, q, ep, eo, f'{what} after {time.perf_counter() - t0:.4g} s; best '
                    f'residual {ep:.3g} m, {eo:.3g} rad', iterations=iters, solver='numeric:lm')
