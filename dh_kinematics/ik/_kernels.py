"""Compiled IK loops: the pose error and one Levenberg-Marquardt attempt, all in numba.

The FK product, the Jacobian and the log map come from the chain and transform kernels, so
each formula still exists once. Documentation of the method is in :mod:`.numeric`.
"""

import math

import numba
import numpy as np

from .._kernels import _fk_into, _jacobian_into, _unpack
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


@numba.njit(**_JIT)
def lm_attempt(q0, packed, T_target, lo, hi, w, tol_p, tol_o, position_only, max_iterations):
    """One damped least-squares attempt from q0; returns (q, |e_p|, |e_o|, iterations, ok).

    Minimizes e^T W e over q within [lo, hi] (clipped steps), W = diag(w) (w[3:] = 0 for
    position only), with Levenberg-Marquardt damping adapted per step.
    """
    n = q0.shape[0]
    params, modified, T_tool, has_tool = _unpack(n, packed)
    m = n + 1 + (1 if has_tool else 0)
    frames, A = np.empty((m, 4, 4)), np.empty((4, 4))
    J, H, L = np.empty((6, n)), np.empty((n, n)), np.empty((n, n))
    g, dq = np.empty(n), np.empty(n)
    e, e_new = np.empty(6), np.empty(6)
    tmp3, aa = np.empty((3, 3)), np.empty(4)
    q = np.minimum(np.maximum(q0, lo), hi)
    q_new = q.copy()
    _fk_into(q, params, modified, T_tool, has_tool, A, frames)
    ep, eo = pose_error_into(frames[m - 1], T_target, tmp3, aa, e)
    cost = 0.0
    for r in range(6):
        cost += w[r] * e[r] * e[r]
    lam = 1e-3
    it = 0
    while it < max_iterations:
        if ep <= tol_p and (position_only or eo <= tol_o):
            return q, ep, eo, it, True
        it += 1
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
        improved = False
        while lam < 1e8:
            for i in range(n):
                H[i, i] += lam
            okc = _solve_spd(H, g, L, dq)
            for i in range(n):
                H[i, i] -= lam
            if okc:
                for i in range(n):
                    q_new[i] = min(max(q[i] + dq[i], lo[i]), hi[i])
                _fk_into(q_new, params, modified, T_tool, has_tool, A, frames)
                ep_new, eo_new = pose_error_into(frames[m - 1], T_target, tmp3, aa, e_new)
                c_new = 0.0
                for r in range(6):
                    c_new += w[r] * e_new[r] * e_new[r]
                if c_new < cost:
                    q[:] = q_new
                    e[:] = e_new
                    ep, eo, cost = ep_new, eo_new, c_new
                    lam = max(lam * 0.5, 1e-9)
                    improved = True
                    break
            lam *= 10.0
        if not improved:
            _fk_into(q, params, modified, T_tool, has_tool, A, frames)  # restore frames of q
            break
    return q, ep, eo, it, ep <= tol_p and (position_only or eo <= tol_o)


@numba.njit(**_JIT)
def _solve_one(q0, packed, T, lo, hi, w, tol_p, tol_o, position_only, max_iterations,
               restarts):
    """lm_attempt from q0, then up to ``restarts`` random starts within [lo, hi]."""
    q, ep, eo, it, ok = lm_attempt(q0, packed, T, lo, hi, w, tol_p, tol_o, position_only,
                                   max_iterations)
    k = 0
    while not ok and k < restarts:
        start = lo + np.random.random(lo.shape[0]) * (hi - lo)
        q2, ep2, eo2, it2, ok2 = lm_attempt(start, packed, T, lo, hi, w, tol_p, tol_o,
                                            position_only, max_iterations)
        if ok2 or ep2 + eo2 < ep + eo:
            q, ep, eo, ok = q2, ep2, eo2, ok2
        k += 1
    return q, ep, eo, ok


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
        np.random.seed(seed)
        q = Q0[0].copy()
        for k in range(N):
            q, ep[k], eo[k], ok[k] = _solve_one(q, packed, T[k], lo, hi, w, tol_p, tol_o,
                                                position_only, max_iterations, restarts)
            Q[k] = q
        return Q, ep, eo, ok
    for k in numba.prange(N):
        np.random.seed(seed + k)  # reproducible whatever the thread that takes target k
        Q[k], ep[k], eo[k], ok[k] = _solve_one(Q0[k], packed, T[k], lo, hi, w, tol_p, tol_o,
                                               position_only, max_iterations, restarts)
    return Q, ep, eo, ok
