"""Compiled IK loops: the pose error and one Levenberg-Marquardt attempt, all in numba.

The FK product, the Jacobian and the log map come from the chain and transform kernels, so
each formula still exists once. Documentation of the method is in :mod:`.numeric`.
"""

import math

import numba
import numpy as np

from .._kernels import (_fk_into, _jacobian_into, _unpack, has_tool_at, is_prismatic_at,
                        n_frames, PRISMATIC_COLUMN)
from ..transforms._kernels import _axis_angle_from_matrix

_JIT = dict(cache=True, nogil=True, fastmath=False, error_model='numpy')


@numba.njit(**_JIT)
def pose_error_into(T, T_target, tmp3, aa, e):
    """Write e = (p_t - p, r(R_t R^T)) into e (6,); return (|e_p|, |e_o|).

    ``tmp3`` (3, 3) and ``aa`` (4,) are scratch arrays.
    """
    for r in range(3):
        e[r] = T_target[r, 3] - T[r, 3]
        for c in range(3):
            tmp3[r, c] = (T_target[r, 0] * T[c, 0] + T_target[r, 1] * T[c, 1]
                          + T_target[r, 2] * T[c, 2])
    _axis_angle_from_matrix(tmp3, aa)
    for r in range(3):
        e[3 + r] = aa[r] * aa[3]
    return math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), abs(aa[3])


@numba.njit(**_JIT)
def pose_error_batch(T, T_target):
    """Pose errors of (N, 4, 4) reached frames against (N, 4, 4) targets: (N, 6), (N,), (N,)."""
    N = T.shape[0]
    e = np.empty((N, 6))
    ep, eo = np.empty(N), np.empty(N)
    tmp3, aa = np.empty((3, 3)), np.empty(4)
    for k in range(N):
        ep[k], eo[k] = pose_error_into(T[k], T_target[k], tmp3, aa, e[k])
    return e, ep, eo


@numba.njit(**_JIT)
def _solve_spd(H, g, L, x):
    """Solve H x = g for a symmetric positive definite H by Cholesky; False if not SPD."""
    n = H.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = H[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if s <= 0.0:
                    return False
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    for i in range(n):                       # L y = g
        s = g[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):           # L^T x = y
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return True


#: Damping factor lambda_0 of W_N = lambda_0 E I (Chan & Lawrence 1988, RTB's "chan" LM).
LAMBDA_0 = 0.1
_TWO_PI = 2.0 * math.pi


@numba.njit(**_JIT)
def lm_attempt(q, packed, T_target, lo, hi, w, tol_p, tol_o, position_only, max_iterations):
    """One damped least-squares attempt, updating q (n,) in place.

    Each step solves (J^T W J + lambda_0 E I) dq = J^T W e with E = e^T W e / 2, W = diag(w)
    (w[3:] = 0 for position only): damping that vanishes at the solution, so the last steps
    are Gauss-Newton. Revolute joints move freely (their limits are met afterwards by 2 pi
    shifts, :func:`wrap_into_limits`); prismatic joints are clipped into [lo, hi].
    Returns (|e_p|, |e_o|, iterations, converged).
    """
    n = q.shape[0]
    params, modified, T_tool, has_tool = _unpack(n, packed)
    m = n_frames(n, has_tool)
    frames, A = np.empty((m, 4, 4)), np.empty((4, 4))
    J, H, L = np.empty((6, n)), np.empty((n, n)), np.empty((n, n))
    g, dq = np.empty(n), np.empty(n)
    e = np.empty(6)
    tmp3, aa = np.empty((3, 3)), np.empty(4)
    it = 0
    while True:
        _fk_into(q, params, modified, T_tool, has_tool, A, frames)
        ep, eo = pose_error_into(frames[m - 1], T_target, tmp3, aa, e)
        if ep <= tol_p and (position_only or eo <= tol_o):
            return ep, eo, it, True
        if it >= max_iterations or not (math.isfinite(ep) and math.isfinite(eo)):
            return ep, eo, it, False
        it += 1
        E = 0.0
        for r in range(6):
            E += 0.5 * w[r] * e[r] * e[r]
        _jacobian_into(frames, params, modified, J)
        for i in range(n):
            s = 0.0
            for r in range(6):
                s += J[r, i] * w[r] * e[r]
            g[i] = s
            for j in range(i + 1):
                s = 0.0
                for r in range(6):
                    s += J[r, i] * w[r] * J[r, j]
                H[i, j] = s
                H[j, i] = s
            H[i, i] += LAMBDA_0 * E + 1e-12
        if not _solve_spd(H, g, L, dq):
            return ep, eo, it, False
        for i in range(n):
            q[i] += dq[i]
            if params[i, PRISMATIC_COLUMN] != 0.0:
                q[i] = min(max(q[i], lo[i]), hi[i])


@numba.njit(**_JIT)
def wrap_into_limits(q, seed, lo, hi, packed):
    """Shift revolute joints of q by multiples of 2 pi into [lo, hi], each nearest the seed.

    Returns False (q partly shifted) when some joint has no such shift or is not finite.
    """
    n = q.shape[0]
    for i in range(n):
        v = q[i]
        if not math.isfinite(v):
            return False
        if is_prismatic_at(packed, i):               # prismatic: no shift
            if v < lo[i] or v > hi[i]:
                return False
            continue
        k_lo = math.ceil((lo[i] - v) / _TWO_PI)
        k_hi = math.floor((hi[i] - v) / _TWO_PI)
        if k_lo > k_hi:
            return False
        k = min(max(round((seed[i] - v) / _TWO_PI), k_lo), k_hi)
        v += k * _TWO_PI
        q[i] = min(max(v, lo[i]), hi[i])             # rounding of v + 2 pi k at a limit
    return True


@numba.njit(**_JIT)
def solution_score(q, seed, lo, hi, farthest_from_limits):
    """Return the order key of a solution (smaller first).

    The squared distance to the seed, or with ``farthest_from_limits`` minus the smallest
    margin to a limit relative to the joint's range.
    """
    if farthest_from_limits:
        sc = math.inf
        for i in range(q.shape[0]):
            span = max(hi[i] - lo[i], 1e-12)
            sc = min(sc, min(q[i] - lo[i], hi[i] - q[i]) / span)
        return -sc
    sc = 0.0
    for i in range(q.shape[0]):
        sc += (q[i] - seed[i]) ** 2
    return sc


@numba.njit(**_JIT)
def end_error_into(q, packed, T_target, frames, A, tmp3, aa, e):
    """(|e_p|, |e_o|) of the end frame of q against T_target, with scratch arrays as above."""
    params, modified, T_tool, has_tool = _unpack(q.shape[0], packed)
    _fk_into(q, params, modified, T_tool, has_tool, A, frames)
    return pose_error_into(frames[frames.shape[0] - 1], T_target, tmp3, aa, e)


@numba.njit(**_JIT)
def end_error(q, packed, T_target):
    """(|e_p|, |e_o|) of the end frame of q against T_target: the final check of an answer."""
    n = q.shape[0]
    m = n_frames(n, has_tool_at(packed, n))
    return end_error_into(q, packed, T_target, np.empty((m, 4, 4)), np.empty((4, 4)),
                          np.empty((3, 3)), np.empty(4), np.empty(6))


@numba.njit(**_JIT)
def random_start(lo, hi, rs_base, k, q):
    """Attempt k's start: uniform within [lo, hi], the same for a given (rs_base, k)."""
    np.random.seed((rs_base + 7919 * k) % 4294967296)
    for i in range(q.shape[0]):
        q[i] = lo[i] + np.random.random() * (hi[i] - lo[i])


@numba.njit(**_JIT)
def lm_solve(seed, packed, T, lo, hi, w, tol_p, tol_o, position_only, max_iterations,
             first, last, rs_base):
    """Run attempts first .. last - 1 (0: the seed, k: random_start k) until one succeeds.

    Success means converged, shifted into the limits nearest the seed and re-checked with FK.
    Returns (q, |e_p|, |e_o|, iterations, next attempt, ok); without success, q is the attempt
    with the smallest residual (not shifted into the limits).
    """
    n = seed.shape[0]
    q = np.empty(n)
    best = seed.copy()
    best_ep, best_eo = math.inf, math.inf
    iters = 0
    for k in range(first, last):
        if k == 0:
            q[:] = seed
        else:
            random_start(lo, hi, rs_base, k, q)
        ep, eo, it, conv = lm_attempt(q, packed, T, lo, hi, w, tol_p, tol_o, position_only,
                                      max_iterations)
        iters += it
        if conv and wrap_into_limits(q, seed, lo, hi, packed):
            ep, eo = end_error(q, packed, T)
            if ep <= tol_p and (position_only or eo <= tol_o):
                return q, ep, eo, iters, k + 1, True
        if ep + eo < best_ep + best_eo:
            best[:] = q
            best_ep, best_eo = ep, eo
    return best, best_ep, best_eo, iters, last, False


@numba.njit(parallel=True, **_JIT)
def lm_batch(Q0, packed, T, lo, hi, w, tol_p, tol_o, position_only, max_iterations,
             restarts, seed, path):
    """Solve N targets T (N, 4, 4) from seeds Q0 (N, n): (Q, |e_p|, |e_o|, ok), each (N, ...).

    ``path``: targets are consecutive poses of one path; each is solved on one thread from
    the previous solution (warm start, continuous branches). Otherwise targets are independent
    and spread over the threads.
    """
    N, n = Q0.shape
    Q = np.empty((N, n))
    ep, eo = np.empty(N), np.empty(N)
    ok = np.zeros(N, dtype=np.bool_)
    if path:
        q = Q0[0].copy()
        for k in range(N):
            q, ep[k], eo[k], _, _, ok[k] = lm_solve(q, packed, T[k], lo, hi, w, tol_p, tol_o,
                                                    position_only, max_iterations, 0,
                                                    restarts + 1, seed + 1000003 * k)
            Q[k] = q
        return Q, ep, eo, ok
    for k in numba.prange(N):
        Q[k], ep[k], eo[k], _, _, ok[k] = lm_solve(Q0[k], packed, T[k], lo, hi, w, tol_p, tol_o,
                                                   position_only, max_iterations, 0,
                                                   restarts + 1, seed + 1000003 * k)
    return Q, ep, eo, ok
