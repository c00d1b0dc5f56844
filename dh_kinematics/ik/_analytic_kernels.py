"""Compiled closed forms: every solution of a pose, shifted into the limits, checked with FK.

The derivations are in :mod:`.analytic`, which recognises the structures and calls these.
Candidates are joint values q (not DH angles): q_i = theta_i - theta offset_i for a revolute
joint and q_i = d_i - d offset_i for a prismatic one.
"""

import math

import numba
import numpy as np

from ._kernels import _TWO_PI, end_error_into, solution_score, wrap_into_limits
from .._kernels import (_affine_product, _unpack, dh_matrix, has_tool_at, is_prismatic_at,
                        n_frames, PRISMATIC_COLUMN)
from ..transforms._kernels import _euler_zyz_from_matrix, _invert_transform

_JIT = dict(cache=True, nogil=True, fastmath=False, error_model='numpy')
_EPS = 1e-9
#: Family codes of :func:`candidates` / :func:`solutions` (the registry with their names and
#: recognizers is :data:`.analytic.FAMILIES`).
PLANAR_2R, PLANAR_3R, UR, SPHERICAL_WRIST, RRP_SPHERICAL_WRIST = 1, 2, 3, 4, 5
CODES = (PLANAR_2R, PLANAR_3R, UR, SPHERICAL_WRIST, RRP_SPHERICAL_WRIST)
MAX_SOLUTIONS = 8


@numba.njit(**_JIT)
def _two_link(x, y, a1, a2, out):
    """(theta_1, theta_2) rows of out (2, 2) with a1 (c1, s1) + a2 (c12, s12) = (x, y).

    Spong Example 3.1 (law of cosines, elbow down and up); returns the number of rows (0-2).
    """
    c2 = (x * x + y * y - a1 * a1 - a2 * a2) / (2 * a1 * a2)
    if not (-1 - 1e-12 <= c2 <= 1 + 1e-12):
        return 0
    c2 = min(1.0, max(-1.0, c2))
    s2 = math.sqrt(1 - c2 * c2)
    k = 0
    for s in (s2, -s2):
        if k == 1 and s2 == 0.0:
            break                                # fully stretched or folded: one solution
        out[k, 1] = math.atan2(s, c2)
        out[k, 0] = math.atan2(y, x) - math.atan2(a2 * s, a1 + a2 * c2)
        k += 1
    return k


@numba.njit(**_JIT)
def _planar(params, T, three, Th):
    a1, a2 = params[0, 0], params[1, 0]
    x, y = T[0, 3], T[1, 3]
    phi = math.atan2(T[1, 0], T[0, 0])
    if three:
        x, y = x - params[2, 0] * math.cos(phi), y - params[2, 0] * math.sin(phi)
    tt = np.empty((2, 2))
    k = _two_link(x, y, a1, a2, tt)
    for i in range(k):
        Th[i, 0], Th[i, 1] = tt[i, 0], tt[i, 1]
        if three:
            Th[i, 2] = phi - tt[i, 0] - tt[i, 1]
    return k


@numba.njit(**_JIT)
def _q(theta, row):
    """Joint value of a revolute joint from its DH angle theta."""
    return theta - row[4]


@numba.njit(**_JIT)
def _ur(params, T, theta6_free, Th):
    """UR-type arm: theta_1 from the wrist point, theta_5, theta_6, then a 2R problem."""
    a2, a3, d4, d6 = params[1, 0], params[2, 0], params[3, 3], params[5, 3]
    px, py = T[0, 3] - d6 * T[0, 2], T[1, 3] - d6 * T[1, 2]
    r = math.hypot(px, py)
    if r < abs(d4) - 1e-12 or r < _EPS:
        return 0
    phi = math.atan2(py, px)
    base = math.asin(max(-1.0, min(1.0, d4 / r)))
    A1, A5, A6 = np.empty((4, 4)), np.empty((4, 4)), np.empty((4, 4))
    I1, I5, I6 = np.empty((4, 4)), np.empty((4, 4)), np.empty((4, 4))
    M, T14, tt = np.empty((4, 4)), np.empty((4, 4)), np.empty((2, 2))
    k = 0
    for t1 in (phi + base, phi + math.pi - base):
        s1, c1 = math.sin(t1), math.cos(t1)
        c5 = T[0, 2] * s1 - T[1, 2] * c1                  # z_6 . z_1 = c5
        if abs(c5) > 1 + 1e-12:
            continue
        c5 = max(-1.0, min(1.0, c5))
        xz1 = T[0, 0] * s1 - T[1, 0] * c1                  # x_6 . z_1 = s5 c6
        yz1 = T[0, 1] * s1 - T[1, 1] * c1                  # y_6 . z_1 = -s5 s6
        t5a = math.acos(c5)
        for b in range(2):
            if b == 1 and t5a == 0.0:
                break                                     # wrist singular: one theta_5
            t5 = t5a if b == 0 else -t5a
            s5 = math.sin(t5)
            t6 = theta6_free if abs(s5) < 1e-10 else math.atan2(-yz1 / s5, xz1 / s5)
            dh_matrix(_q(t1, params[0]), params[0], False, A1)
            dh_matrix(_q(t5, params[4]), params[4], False, A5)
            dh_matrix(_q(t6, params[5]), params[5], False, A6)
            _invert_transform(A1, I1)
            _invert_transform(A5, I5)
            _invert_transform(A6, I6)
            _affine_product(I1, T, M)                     # T_4^1 = A_1^-1 T_6^0 A_6^-1 A_5^-1
            _affine_product(M, I6, T14)
            _affine_product(T14, I5, M)
            t234 = math.atan2(M[1, 0], M[0, 0])
            m = _two_link(M[0, 3], M[1, 3], a2, a3, tt)
            for i in range(m):
                Th[k, 0], Th[k, 1], Th[k, 2] = t1, tt[i, 0], tt[i, 1]
                Th[k, 3], Th[k, 4], Th[k, 5] = t234 - tt[i, 0] - tt[i, 1], t5, t6
                k += 1
    return k


@numba.njit(**_JIT)
def _wrist(params, T, R03, theta4_free, Th, k):
    """Rows k, k + 1 of Th: theta_4..6 from R_6^3 = R_3^0^T R_6^0 as ZYZ angles (eq. 2.29-2.38).

    R_6^3 = R_{z,theta4} R_{y,-s theta5} R_{z,theta6} (s = sin alpha_4); both branches
    (theta_5, theta_4 + pi, theta_6 + pi). At the wrist singularity theta_4 = theta4_free.
    """
    R36, zyz = np.empty((3, 3)), np.empty(3)
    for r in range(3):
        for c in range(3):
            R36[r, c] = R03[0, r] * T[0, c] + R03[1, r] * T[1, c] + R03[2, r] * T[2, c]
    _euler_zyz_from_matrix(R36, 1e-15, zyz)
    f, th, p = zyz[0], zyz[1], zyz[2]
    if th < 1e-10:
        f, p = theta4_free, p + f - theta4_free
    s4a = params[3, 2]
    Th[k, 3], Th[k, 4], Th[k, 5] = f, -s4a * th, p
    Th[k + 1, 3], Th[k + 1, 4], Th[k + 1, 5] = f + math.pi, s4a * th, p + math.pi


@numba.njit(**_JIT)
def _R03(params, Th, k):
    """R_3^0 of the arm angles in row k of Th (joint 3 prismatic or revolute)."""
    A, B, C = np.empty((4, 4)), np.empty((4, 4)), np.empty((4, 4))
    q = np.empty(3)
    for i in range(3):
        prismatic = params[i, PRISMATIC_COLUMN] != 0.0
        q[i] = Th[k, i] - (params[i, 3] if prismatic else params[i, 4])
    dh_matrix(q[0], params[0], False, A)
    dh_matrix(q[1], params[1], False, B)
    _affine_product(A, B, C)
    dh_matrix(q[2], params[2], False, A)
    _affine_product(C, A, B)
    return B[:3, :3]


@numba.njit(**_JIT)
def _spherical_wrist(params, T, theta4_free, Th):
    """PUMA- and industrial-type arm: wrist centre -> theta_1, then a 2R problem in frame 1.

    The wrist centre p (relative to o_0 + d_1 z_0) has p . z_1 = d_2 + d_3 (the lateral offset,
    which o_1 does not change), giving theta_1; in frame 1, whose origin is a_1 along x_1 (the
    shoulder offset of KUKA / ABB / Fanuc arms), X = p . x_1 - a_1 and Y = p . y_1 are reached
    by links a_2 and |(a_3, d_4)|.
    """
    a1, d1, a2, a3 = params[0, 0], params[0, 3], params[1, 0], params[2, 0]
    d4, d6 = params[3, 3], params[5, 3]
    s1a, s3a = params[0, 2], params[2, 2]
    off = (params[1, 3] + params[2, 3]) / s1a
    px, py, pz = T[0, 3] - d6 * T[0, 2], T[1, 3] - d6 * T[1, 2], T[2, 3] - d6 * T[2, 2] - d1
    r = math.hypot(px, py)
    if r < abs(off) - 1e-12 or r < _EPS:
        return 0
    phi = math.atan2(py, px)
    base = math.asin(max(-1.0, min(1.0, off / r)))
    L, beta = math.hypot(a3, d4), math.atan2(s3a * d4, a3)
    tt = np.empty((2, 2))
    k = 0
    for t1 in (phi + base, phi + math.pi - base):
        X = px * math.cos(t1) + py * math.sin(t1) - a1     # (p - o_1) . x_1
        Y = s1a * pz                                       # p . y_1, y_1 = (0, 0, s1a)
        m = _two_link(X, Y, a2, L, tt)
        for i in range(m):
            Th[k, 0], Th[k, 1], Th[k, 2] = t1, tt[i, 0], tt[i, 1] + beta
            Th[k + 1, 0], Th[k + 1, 1], Th[k + 1, 2] = Th[k, 0], Th[k, 1], Th[k, 2]
            _wrist(params, T, _R03(params, Th, k), theta4_free, Th, k)
            k += 2
    return k


@numba.njit(**_JIT)
def _rrp_spherical_wrist(params, T, theta4_free, Th):
    """Stanford-type arm (R R P, a_1..3 = 0, alpha_1, alpha_2 = +-90, alpha_3 = 0).

    With sigma_i = sin alpha_i, z_1 = (sigma_1 s1, -sigma_1 c1, 0) and z_2 = (sigma_2 s2 c1,
    sigma_2 s2 s1, -sigma_1 sigma_2 c2), the wrist centre is o_c = o_1 + d_2 z_1 + D z_2 with
    D = d_3 + d_4 (Spong sec. 3.3.2, spherical configuration). In frame 0 its (x, y) is
    R_{z,theta1} (u, -sigma_1 d_2) with u = sigma_2 D s2 = +-sqrt(r^2 - d_2^2), giving theta_1;
    D c2 = -sigma_1 sigma_2 (z_c - d_1) and D = +-|(u, D c2)| give theta_2 and d_3. Up to 4 arm
    solutions x 2 wrist branches.
    """
    d1, d2, d4, d6 = params[0, 3], params[1, 3], params[3, 3], params[5, 3]
    s1a, s2a = params[0, 2], params[1, 2]
    px, py, pz = T[0, 3] - d6 * T[0, 2], T[1, 3] - d6 * T[1, 2], T[2, 3] - d6 * T[2, 2]
    r2 = px * px + py * py
    if r2 < d2 * d2 - 1e-12:
        return 0
    u0 = math.sqrt(max(0.0, r2 - d2 * d2))
    v = -s1a * s2a * (pz - d1)                            # D c2
    phi = math.atan2(py, px)
    k = 0
    for b in range(2):
        if b == 1 and u0 == 0.0:
            break                                         # o_c over the z_0 axis
        u = u0 if b == 0 else -u0
        t1 = phi - math.atan2(-s1a * d2, u)
        D0 = math.hypot(u, v)
        if D0 < _EPS:
            continue
        for D in (D0, -D0):
            t2 = math.atan2(s2a * u / D, v / D)
            Th[k, 0], Th[k, 1], Th[k, 2] = t1, t2, D - d4
            Th[k + 1, 0], Th[k + 1, 1], Th[k + 1, 2] = t1, t2, D - d4
            _wrist(params, T, _R03(params, Th, k), theta4_free, Th, k)
            k += 2
    return k


@numba.njit(**_JIT)
def candidates(kind, packed, T_0_end, seed):
    """Raw closed-form joint vectors (k, n) of the end pose T_0_end (tool removed here).

    Revolute values are wrapped into (-pi, pi]; not yet checked, may repeat at singularities.
    """
    n = seed.shape[0]
    params, modified, T_tool, has_tool = _unpack(n, packed)
    T = np.empty((4, 4))
    if has_tool:
        inv = np.empty((4, 4))
        _invert_transform(T_tool, inv)
        _affine_product(T_0_end, inv, T)
    else:
        T[:, :] = T_0_end
    Th = np.zeros((MAX_SOLUTIONS, n))
    if kind == PLANAR_2R or kind == PLANAR_3R:
        k = _planar(params, T, kind == PLANAR_3R, Th)
    elif kind == UR:
        k = _ur(params, T, seed[5] + params[5, 4], Th)
    elif kind == SPHERICAL_WRIST:
        k = _spherical_wrist(params, T, seed[3] + params[3, 4], Th)
    elif kind == RRP_SPHERICAL_WRIST:
        k = _rrp_spherical_wrist(params, T, seed[3] + params[3, 4], Th)
    else:
        raise ValueError('candidates: unknown analytic family code')
    Q = Th[:k]
    for s in range(k):
        for i in range(n):
            if params[i, PRISMATIC_COLUMN] != 0.0:
                Q[s, i] = Th[s, i] - params[i, 3]
            else:
                t = Th[s, i] - params[i, 4]
                Q[s, i] = t - _TWO_PI * math.floor((t + math.pi) / _TWO_PI)
    return Q


@numba.njit(**_JIT)
def solutions(kind, packed, T_0_end, seed, lo, hi, tol_p, tol_o, position_only,
              farthest_from_limits):
    """Every distinct closed-form solution meeting the tolerances, best first.

    Each revolute joint is shifted by 2 pi into the limits nearest the seed (or, when no shift
    fits, just nearest the seed), then checked with FK. Order: distance to the seed, or the
    normalized margin to the nearest limit (largest first) when ``farthest_from_limits``.
    Returns (Q (k, n), |e_p| (k,), |e_o| (k,), within limits (k,)).
    """
    Q = candidates(kind, packed, T_0_end, seed)
    k, n = Q.shape
    out = np.empty((k, n))
    ep, eo, score = np.empty(k), np.empty(k), np.empty(k)
    inside = np.zeros(k, dtype=np.bool_)
    q = np.empty(n)
    frames = np.empty((n_frames(n, has_tool_at(packed, n)), 4, 4))
    A, tmp3, aa, e = np.empty((4, 4)), np.empty((3, 3)), np.empty(4), np.empty(6)
    m = 0
    for s in range(k):
        q[:] = Q[s]
        ins = wrap_into_limits(q, seed, lo, hi, packed)
        if not ins:
            for i in range(n):
                q[i] = Q[s, i]
                if not is_prismatic_at(packed, i):
                    q[i] += _TWO_PI * round((seed[i] - q[i]) / _TWO_PI)
        e_p, e_o = end_error_into(q, packed, T_0_end, frames, A, tmp3, aa, e)
        if not (e_p <= tol_p and (position_only or e_o <= tol_o)):
            continue
        dup = False
        for t in range(m):
            dmax = 0.0
            for i in range(n):
                dmax = max(dmax, abs(out[t, i] - q[i]))
            if dmax <= 1e-9:
                dup = True
                break
        if dup:
            continue
        # insertion into the ordered list
        sc = solution_score(q, seed, lo, hi, farthest_from_limits)
        j = m
        while j > 0 and score[j - 1] > sc:
            out[j] = out[j - 1]
            ep[j], eo[j], score[j], inside[j] = ep[j - 1], eo[j - 1], score[j - 1], inside[j - 1]
            j -= 1
        out[j] = q
        ep[j], eo[j], score[j], inside[j] = e_p, e_o, sc, ins
        m += 1
    return out[:m], ep[:m], eo[:m], inside[:m]
