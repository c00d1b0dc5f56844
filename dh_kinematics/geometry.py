"""Lines and frames: the joint axes' geometry and Spong's DH frame assignment (sec. 3.2.2).

A joint axis is a line: a point p and a unit direction u. This module has what the URDF import
(:mod:`dh_kinematics.urdf_import`) and the closed forms' recognizers
(:mod:`dh_kinematics.ik.families`) share: closest points of two lines, their distance, a
unit normal, the common normal of consecutive axes, a frame and the DH row between two
frames (eq. 3.10, both conventions), and the two frame assignments of the book's procedure
(standard, Spong; modified, Craig) at q = 0. Tolerances are the named constants below, the
only ones these modules use.

The assignment's degenerate cases, decided the same way every time:

* parallel axes: the common normal through the previous origin (d chosen 0, as the book does);
* intersecting axes: o at the intersection, x = z_{i-1} x z_i (a = 0);
* coincident axes: x kept from the previous frame, o = the previous origin (a = 0, d = 0);
* the direction of each x: the one within 90 degrees of the previous x (|theta offset| <= 90
  deg; a may then be negative, as in the UR table's a_2);
* the last frame (standard): z_n = z_{n-1} (alpha_n = 0) with o_n at the tip's origin as far
  as d_n (along z_{n-1}) and a_n (along x_n, toward the tip) reach; under Craig's convention
  o_n on axis n;
* frame 0 (standard): o_0 and x_0 at the foot and direction of the first common normal, so
  d_1 = theta_1 = 0.
"""

import math

import numpy as np

from .kernels.chain import TOLERANCES

# The tolerances are defined once, in native/tolerances.hpp (which says what each means),
# and read here by name.
#: Axes closer than this (metres; radians for directions) count as meeting / parallel: the
#: geometric families' test, the URDF import's, and how far a rounded table may be rounded.
GEOMETRY_TOL = TOLERANCES['GEOMETRY_TOL']
#: A DH value this close to a pattern (a twist of 0 or 90 deg, a zero length) has it.
EXACT_TOL = TOLERANCES['EXACT_TOL']
#: Angles and lengths this close to 0, +-pi/2, +-pi are written exactly by the URDF import.
SNAP_TOL = TOLERANCES['SNAP_TOL']
#: Axes at least this far from parallel / from meeting, for a closed form to use them.
DISTINCT_TOL = TOLERANCES['DISTINCT_TOL']
#: A robot within these of a family's pattern (rad, m) is near it (a calibrated arm).
NEAR_ANGLE = TOLERANCES['NEAR_ANGLE']
NEAR_OFFSET = TOLERANCES['NEAR_OFFSET']
#: any_normal makes a base axis perpendicular to u and keeps it if at least this long.
NORMAL_MIN = 0.1


def unit(v):
    """Return v / |v|."""
    return v / np.linalg.norm(v)


def any_normal(u):
    """Return a unit vector perpendicular to u: the base x axis made perpendicular, else y."""
    for e in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
        v = e - np.dot(e, u) * u
        if np.linalg.norm(v) > NORMAL_MIN:
            return v / np.linalg.norm(v)
    raise AssertionError('unreachable')


def sin_between(u, v):
    """Return |u x v|: the sine of the angle between unit directions u and v."""
    return float(np.linalg.norm(np.cross(u, v)))


def distance_to_line(point, p, u):
    """Return the distance of ``point`` from the line through p along the unit u."""
    w = point - p
    return float(np.linalg.norm(w - np.dot(w, u) * u))


def line_gap(p1, u1, p2, u2):
    """Return the distance between two lines (for parallel lines, between the lines)."""
    n = np.cross(u1, u2)
    if np.linalg.norm(n) < GEOMETRY_TOL:
        return distance_to_line(p2, p1, u1)
    return float(abs(np.dot(p2 - p1, n)) / np.linalg.norm(n))


def closest_parameters(p1, u1, p2, u2, unit=False):
    """Return (t1, t2): p1 + t1 u1 and p2 + t2 u2 are the closest points of two skew lines.

    u1 and u2 are directions, not parallel; u . u is computed unless ``unit`` says they are
    unit vectors (u . u = 1 taken as exact: the last bits then differ from those computed).
    """
    w = p1 - p2
    b = np.dot(u1, u2)
    a, c = (1.0, 1.0) if unit else (np.dot(u1, u1), np.dot(u2, u2))
    d, e = np.dot(u1, w), np.dot(u2, w)
    den = a * c - b * b
    return (b * e - c * d) / den, (a * e - b * d) / den


def foot(point, p, u):
    """Return the point of the line through p along the unit u nearest ``point``."""
    return p + np.dot(point - p, u) * u


def nearest_to_lines(P, U):
    """Return the point nearest the lines through P (k, 3) along the units U (k, 3).

    Least squares: sum_i (I - u_i u_i^T) (x - p_i) = 0, for lines not all parallel.
    """
    A, b = np.zeros((3, 3)), np.zeros(3)
    for p, u in zip(P, U):
        N = np.eye(3) - np.outer(u, u)
        A += N
        b += N @ p
    return np.linalg.solve(A, b)


def meeting_point(p1, u1, p2, u2):
    """Return the point where two lines meet: the midpoint of their closest points."""
    t1, t2 = closest_parameters(p1, u1, p2, u2)
    return 0.5 * (p1 + t1 * u1 + p2 + t2 * u2)


def common_normal(p1, u1, p2, u2, prev_origin, prev_x):
    """Return feet f1 (line 1), f2 (line 2) and the unit direction x of the normal, 1 -> 2.

    Parallel lines: the normal through ``prev_origin``; coincident ones: ``prev_x`` made
    perpendicular; intersecting ones: x = u1 x u2, the feet each on its own line (a tiny real
    gap is kept in a, not lost).
    """
    w = np.cross(u1, u2)
    s = float(np.linalg.norm(w))
    if s < GEOMETRY_TOL:                      # parallel: the normal through prev_origin
        f1 = p1 + np.dot(prev_origin - p1, u1) * u1
        f2 = p2 + np.dot(f1 - p2, u2) * u2
        d = f2 - f1
        dist = float(np.linalg.norm(d))
        if dist < GEOMETRY_TOL:               # coincident: keep the previous x
            x = prev_x - np.dot(prev_x, u1) * u1
            return f1, f2, x / np.linalg.norm(x)
        return f1, f2, d / dist
    t1, t2 = closest_parameters(p1, u1, p2, u2)
    f1, f2 = p1 + t1 * u1, p2 + t2 * u2
    gap = f2 - f1
    if float(np.linalg.norm(gap)) < GEOMETRY_TOL:     # intersecting: x = z1 x z2
        return f1, f2, w / s
    return f1, f2, gap / np.linalg.norm(gap)


def frame(o, z, x):
    """Return the 4 x 4 frame with origin o, axes x, z x x, z (columns)."""
    T = np.eye(4)
    y = np.cross(z, x)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, o
    return T


def signed_angle(u, v, about):
    """Return the angle from u to v about the unit axis ``about`` (both normal to it)."""
    return math.atan2(float(np.dot(np.cross(u, v), about)), float(np.dot(u, v)))


def dh_row(F_prev, F, modified=False):
    """Return (a, alpha, d, theta) of the row from frame F_prev to F (eq. 3.10).

    Standard: a and alpha along / about the new x_i, d along z_{i-1}. Modified (Craig):
    a_{i-1} and alpha_{i-1} along / about the old x_{i-1}, d_i along the new z_i.
    """
    xp, zp, op = F_prev[:3, 0], F_prev[:3, 2], F_prev[:3, 3]
    x, z, o = F[:3, 0], F[:3, 2], F[:3, 3]
    x_a, z_d = (xp, z) if modified else (x, zp)
    return (float(np.dot(o - op, x_a)), signed_angle(zp, z, x_a), float(np.dot(o - op, z_d)),
            signed_angle(xp, x, z_d))


def toward(x, x_prev):
    """Return x or -x, whichever is within 90 degrees of x_prev (|theta offset| <= 90 deg).

    The common normal's line is fixed by the axes; its direction is free (a negative a is a
    valid DH length), and this choice gives the tables people write (UR: a_2 < 0).
    """
    return -x if float(np.dot(x, x_prev)) < -EXACT_TOL else x


def standard_frames(axes, T_tip):
    """Return frames 0 .. n (4 x 4, in the axes' frame) of Spong's assignment at q = 0.

    ``axes``: [(p_k, u_k)] of the n joints; ``T_tip``: the end frame the last one reaches
    toward.
    """
    n = len(axes)
    p0, u0 = axes[0]
    F = [None] * (n + 1)
    if n == 1:
        ref = T_tip[:3, 3]
        x = ref - p0 - np.dot(ref - p0, u0) * u0
        x = x / np.linalg.norm(x) if np.linalg.norm(x) > GEOMETRY_TOL else any_normal(u0)
        F[0] = frame(p0, u0, x)
    else:
        p1, u1 = axes[1]
        f1, _, x = common_normal(p0, u0, p1, u1, p0, any_normal(u0))
        F[0] = frame(f1, u0, x)                   # d_1 = theta_1 = 0
    for i in range(1, n):
        (pa, ua), (pb, ub) = axes[i - 1], axes[i]
        o_prev, x_prev = F[i - 1][:3, 3], F[i - 1][:3, 0]
        _, f2, x = common_normal(pa, ua, pb, ub, o_prev, x_prev)
        F[i] = frame(f2, ub, toward(x, x_prev))
    # frame n: z_n = z_{n-1} (alpha_n = 0), its origin at the tip's origin where d_n and a_n
    # can put it (the tip in the plane of x_n and z_{n-1}): the UR table's d_6, a planar arm's
    # last a_n
    z, o_prev, x_prev = F[n - 1][:3, 2], F[n - 1][:3, 3], F[n - 1][:3, 0]
    r = T_tip[:3, 3] - o_prev
    d = float(np.dot(r, z))
    radial = r - d * z
    x = radial / np.linalg.norm(radial) if np.linalg.norm(radial) > GEOMETRY_TOL else x_prev
    F[n] = frame(o_prev + d * z + float(np.dot(radial, x)) * x, z, x)
    return F


def modified_frames(axes):
    """Return frames 0 .. n of Craig's assignment at q = 0 (frame 0 = frame 1)."""
    n = len(axes)
    F = [None] * (n + 1)
    prev_o, prev_x = axes[0][0], any_normal(axes[0][1])
    for i in range(n):
        p, u = axes[i]
        if i + 1 < n:
            f1, _, x = common_normal(p, u, axes[i + 1][0], axes[i + 1][1], prev_o, prev_x)
        else:                                     # last axis: the previous x, through it
            f1 = p + np.dot(prev_o - p, u) * u
            x = prev_x - np.dot(prev_x, u) * u
            x = x / np.linalg.norm(x) if np.linalg.norm(x) > GEOMETRY_TOL else any_normal(u)
        x = toward(x, prev_x) if i else x
        F[i + 1] = frame(f1, u, x)
        prev_o, prev_x = f1, x
    F[0] = F[1].copy()
    return F


def snapped(x, values, tol=SNAP_TOL):
    """Return the first of ``values`` within ``tol`` of x, else x."""
    for v in values:
        if abs(x - v) < tol:
            return v
    return x


def snapped_matrix(T, tol=SNAP_TOL):
    """Return a copy of T with its entries within ``tol`` of 0 or +-1 made exact."""
    T = T.copy()
    T[np.abs(T) < tol] = 0.0
    for v in (1.0, -1.0):
        T[np.abs(T - v) < tol] = v
    return T
