"""Closed-form IK, chosen from the DH table's structure (never from the robot's name).

Structures recognised (standard DH, all revolute):

* ``planar_2r`` / ``planar_3r``: every alpha_i = 0 (Spong Example 3.1's elbow manipulator):
  the law of cosines gives elbow up / elbow down; 3R adds the orientation phi = theta_123.
* ``ur``: three parallel axes, the UR family's table alpha = (90, 0, 0, 90, -90, 0) deg with
  a_1 = a_4 = a_5 = a_6 = 0 and d_2 = d_3 = 0: up to 8 solutions (shoulder left/right x
  wrist up/down x elbow up/down).
* ``spherical_wrist``: PUMA-type arms, alpha_1 = +-90 with a_1 = 0, alpha_2 = 0, alpha_3 =
  +-90, and a spherical wrist (a_4 = a_5 = a_6 = 0, d_5 = 0, alpha_5 = -alpha_4 = -+90):
  kinematic decoupling, up to 8 solutions.

Solutions are DH angles theta_i turned into joint values q_i = theta_i - offset_i and wrapped
into (-pi, pi]; :func:`dh_kinematics.ik.solve.solve_ik` adds 2 pi where the limits allow and
checks each against FK. Derivation of ``ur`` (z_1 = (s1, -c1, 0) is the common direction of the
parallel axes): the wrist point o_5 = o_6 - d_6 z_6 lies at distance d_4 from the arm plane,
o_5 . z_1 = d_4, giving theta_1; the z_1-row of R_6^1 is (s5 c6, -s5 s6, c5), giving theta_5 and
theta_6; T_4^1 = A_1^-1 T_6^0 A_6^-1 A_5^-1 leaves a planar 2R problem for theta_2, theta_3 and
theta_234 = theta_2 + theta_3 + theta_4.
"""

import math

import numpy as np

from ..kinematics import link_transforms
from ..transforms.homogeneous import invert_transform

_EPS = 1e-9


def _is(x, v):
    return abs(x - v) < 1e-12


def structure(robot):
    """Return the name of the closed form that applies to ``robot``, or None."""
    if robot.modified or robot.is_prismatic.any():
        return None
    js = robot.joints
    if all(_is(j.alpha, 0.0) for j in js) and robot.n in (2, 3) and \
            all(abs(j.a) > _EPS for j in js[:2]):
        return f'planar_{robot.n}r'
    hp = math.pi / 2
    if robot.n == 6 and all(_is(j.alpha, a) for j, a in zip(js, (hp, 0, 0, hp, -hp, 0))) and \
            all(_is(js[i].a, 0.0) for i in (0, 3, 4, 5)) and _is(js[1].d, 0.0) and \
            _is(js[2].d, 0.0):
        return 'ur'
    if robot.n == 6 and _is(abs(js[0].alpha), hp) and _is(js[0].a, 0.0) and \
            _is(js[1].alpha, 0.0) and _is(abs(js[2].alpha), hp) and abs(js[1].a) > _EPS and \
            _is(abs(js[3].alpha), hp) and _is(js[4].alpha, -js[3].alpha) and \
            all(_is(js[i].a, 0.0) for i in (3, 4, 5)) and _is(js[4].d, 0.0):
        return 'spherical_wrist'
    return None


def _wrap(t):
    return (t + math.pi) % (2 * math.pi) - math.pi


def _two_link(x, y, a1, a2):
    """(theta_1, theta_2) pairs with a1 (c1, s1) + a2 (c12, s12) = (x, y) (Example 3.1)."""
    c2 = (x * x + y * y - a1 * a1 - a2 * a2) / (2 * a1 * a2)
    if c2 > 1 + 1e-12 or c2 < -1 - 1e-12:
        return []
    c2 = min(1.0, max(-1.0, c2))
    out = []
    for s2 in {math.sqrt(1 - c2 * c2), -math.sqrt(1 - c2 * c2)}:
        t2 = math.atan2(s2, c2)
        out.append((math.atan2(y, x) - math.atan2(a2 * s2, a1 + a2 * c2), t2))
    return out


def _planar(robot, T_0_n):
    js = robot.joints
    a1, a2 = js[0].a, js[1].a
    if robot.n == 2:
        x, y = T_0_n[0, 3], T_0_n[1, 3]
        return [np.array(s) for s in _two_link(x, y, a1, a2)]
    phi = math.atan2(T_0_n[1, 0], T_0_n[0, 0])
    a3 = js[2].a
    x, y = T_0_n[0, 3] - a3 * math.cos(phi), T_0_n[1, 3] - a3 * math.sin(phi)
    return [np.array([t1, t2, phi - t1 - t2]) for t1, t2 in _two_link(x, y, a1, a2)]


def _ur(robot, T_0_6, theta6_free):
    js = robot.joints
    a2, a3, d4, d6 = js[1].a, js[2].a, js[3].d, js[5].d  # d1, d5 enter through A_1, A_5
    p6, z6 = T_0_6[:3, 3], T_0_6[:3, 2]
    p5 = p6 - d6 * z6
    r = math.hypot(p5[0], p5[1])
    if r < abs(d4) - 1e-12 or r < _EPS:
        return []
    phi = math.atan2(p5[1], p5[0])
    base = math.asin(max(-1.0, min(1.0, d4 / r)))
    sols = []
    for t1 in (phi + base, phi + math.pi - base):
        s1, c1 = math.sin(t1), math.cos(t1)
        c5 = z6[0] * s1 - z6[1] * c1
        if abs(c5) > 1 + 1e-12:
            continue
        c5 = max(-1.0, min(1.0, c5))
        xz1 = T_0_6[0, 0] * s1 - T_0_6[1, 0] * c1          # x_6 . z_1 = s5 c6
        yz1 = T_0_6[0, 1] * s1 - T_0_6[1, 1] * c1          # y_6 . z_1 = -s5 s6
        for t5 in {math.acos(c5), -math.acos(c5)}:
            s5 = math.sin(t5)
            t6 = theta6_free if abs(s5) < 1e-10 else math.atan2(-yz1 / s5, xz1 / s5)
            q = np.array([t1, 0.0, 0.0, 0.0, t5, t6]) - [j.theta for j in js]
            A = link_transforms(robot, q)
            T14 = invert_transform(A[0], check=False) @ T_0_6 @ \
                invert_transform(A[5], check=False) @ invert_transform(A[4], check=False)
            t234 = math.atan2(T14[1, 0], T14[0, 0])
            for t2, t3 in _two_link(T14[0, 3], T14[1, 3], a2, a3):
                sols.append(np.array([t1, t2, t3, t234 - t2 - t3, t5, t6]))
    return sols


def _spherical_wrist(robot, T_0_6, theta4_free):
    """PUMA-type arm (alpha_1, alpha_3 = +-90, alpha_2 = 0) with a spherical wrist.

    Kinematic decoupling (Spong sec. 3.3): the wrist centre o_c = o_6 - d_6 z_6 = o_4 fixes
    theta_1 (o_c . z_1 = d_2 + d_3), then theta_2, theta_3 as a 2R problem in frame 1 with the
    second link (a_3, d_4) of length hypot(a_3, d_4); R_6^3 = R_3^0^T R_6^0 =
    R_{z,theta4} R_{y,-s theta5} R_{z,theta6} (s = sin alpha_4) gives the wrist angles as ZYZ
    Euler angles (eq. 2.27-2.34), both branches: up to 4 x 2 = 8 solutions.
    """
    from ..transforms.euler import euler_zyz_from_matrix
    js = robot.joints
    d1, a2, a3, d4, d6 = js[0].d, js[1].a, js[2].a, js[3].d, js[5].d
    s1a, s3a, s4a = math.sin(js[0].alpha), math.sin(js[2].alpha), math.sin(js[3].alpha)
    off = (js[1].d + js[2].d) / s1a
    pc = T_0_6[:3, 3] - d6 * T_0_6[:3, 2]
    px, py, pz = pc[0], pc[1], pc[2] - d1
    r = math.hypot(px, py)
    if r < abs(off) - 1e-12 or r < _EPS:
        return []
    phi = math.atan2(py, px)
    base = math.asin(max(-1.0, min(1.0, off / r)))
    L, beta = math.hypot(a3, d4), math.atan2(s3a * d4, a3)
    offsets = np.array([j.theta for j in js])
    sols = []
    for t1 in (phi + base, phi + math.pi - base):
        X = px * math.cos(t1) + py * math.sin(t1)          # p . x_1
        Y = s1a * pz                                       # p . y_1, y_1 = (0, 0, s1a)
        for t2, t in _two_link(X, Y, a2, L):
            t3 = t + beta
            q = np.array([t1, t2, t3, 0.0, 0.0, 0.0]) - offsets
            A = link_transforms(robot, q)
            R03 = (A[0] @ A[1] @ A[2])[:3, :3]
            f, th, p = euler_zyz_from_matrix(R03.T @ T_0_6[:3, :3], check=False)
            if th < 1e-10:
                f, p = theta4_free, p + f - theta4_free   # wrist singular: keep theta_4
            sols.append(np.array([t1, t2, t3, f, -s4a * th, p]))
            sols.append(np.array([t1, t2, t3, f + math.pi, s4a * th, p + math.pi]))
    return sols


def solve_analytic(robot, T_0_end, seed=None):
    """Return (structure name, list of joint vectors) reaching T_0_end, or (None, []).

    ``T_0_end`` is the end frame (tool, or frame n) in frame 0. The list may contain near
    duplicates at singular configurations and answers outside the joint limits; the caller
    verifies each with FK. ``seed`` fixes the free angle at a wrist singularity.
    """
    kind = structure(robot)
    if kind is None:
        return None, []
    T = np.asarray(T_0_end, dtype=float)
    if robot.T_n_tool is not None:
        T = T @ invert_transform(robot.T_n_tool, check=False)
    offsets = np.array([j.theta for j in robot.joints])
    if kind == 'ur':
        free = 0.0 if seed is None else float(seed[5]) + offsets[5]
        thetas = _ur(robot, T, free)
    elif kind == 'spherical_wrist':
        free = 0.0 if seed is None else float(seed[3]) + offsets[3]
        thetas = _spherical_wrist(robot, T, free)
    else:
        thetas = _planar(robot, T)
    return kind, [np.array([_wrap(t) for t in th - offsets]) for th in thetas]
