"""Closed-form IK, chosen from the DH table's structure (never from the robot's name).

Structures recognised (standard DH; the closed forms are compiled, :mod:`._analytic_kernels`):

* ``planar_2r`` / ``planar_3r``: every alpha_i = 0, all revolute (Spong Example 3.1's elbow
  manipulator): the law of cosines gives elbow up / elbow down; 3R adds the orientation
  phi = theta_123.
* ``ur``: three parallel axes, the UR family's table alpha = (90, 0, 0, 90, -90, 0) deg with
  a_1 = a_4 = a_5 = a_6 = 0 and d_2 = d_3 = 0: up to 8 solutions (shoulder left/right x
  wrist up/down x elbow up/down).
* ``spherical_wrist``: PUMA-type arms (R R R), alpha_1 = +-90, alpha_2 = 0, alpha_3 = +-90,
  and a spherical wrist: kinematic decoupling, up to 8 solutions; a shoulder offset a_1 (the
  ortho-parallel KUKA / ABB / Fanuc arms) and an elbow offset a_3 are part of it.
* ``rrp_spherical_wrist``: Stanford-type arms (R R P, Spong Example 3.5), a_1 = a_2 = a_3 = 0,
  alpha_1, alpha_2 = +-90, alpha_3 = 0, and a spherical wrist: up to 4 arm solutions (two of
  them with d_3 of the other sign, usually outside the stroke) x 2 wrist branches.

The spherical wrist is a_4 = a_5 = a_6 = 0, d_5 = 0, alpha_4 = +-90, alpha_5 = -alpha_4,
alpha_6 = 0: the wrist centre o_c = o_6 - d_6 z_6 (eq. 3.40) fixes the arm joints, and
R_6^3 = R_3^0^T R_6^0 = R_{z,theta4} R_{y,-s theta5} R_{z,theta6} (s = sin alpha_4) gives the
wrist angles as ZYZ Euler angles (eq. 2.27-2.38), both branches. At the wrist singularity
(theta_5 = 0) theta_4 is kept from the seed.

Derivation of ``ur`` (z_1 = (s1, -c1, 0) is the common direction of the parallel axes): the
wrist point o_5 = o_6 - d_6 z_6 lies at distance d_4 from the arm plane, o_5 . z_1 = d_4,
giving theta_1; the z_1-row of R_6^1 is (s5 c6, -s5 s6, c5), giving theta_5 and theta_6;
T_4^1 = A_1^-1 T_6^0 A_6^-1 A_5^-1 leaves a planar 2R problem for theta_2, theta_3 and
theta_234 = theta_2 + theta_3 + theta_4.
"""

from dataclasses import dataclass
import math
from typing import Callable, List, Optional, Tuple

import numpy as np

from . import _analytic_kernels as _ak
from ..robot import Robot

_EPS = 1e-9
_HP = math.pi / 2


def _is(x, v):
    return abs(x - v) < 1e-12


def _spherical_wrist(js):
    return all(_is(js[i].a, 0.0) for i in (3, 4, 5)) and _is(js[4].d, 0.0) and \
        _is(abs(js[3].alpha), _HP) and _is(js[4].alpha, -js[3].alpha) and \
        _is(js[5].alpha, 0.0) and not any(js[i].is_prismatic for i in (3, 4, 5))


def _planar(n):
    def recognize(robot):
        js = robot.joints
        return robot.n == n and not any(j.is_prismatic for j in js) and \
            all(_is(j.alpha, 0.0) for j in js) and all(abs(j.a) > _EPS for j in js[:2])
    return recognize


def _is_ur(robot):
    js = robot.joints
    return robot.n == 6 and not any(j.is_prismatic for j in js) and \
        all(_is(j.alpha, a) for j, a in zip(js, (_HP, 0, 0, _HP, -_HP, 0))) and \
        all(_is(js[i].a, 0.0) for i in (0, 3, 4, 5)) and _is(js[1].d, 0.0) and \
        _is(js[2].d, 0.0)


def _is_rrr_spherical_wrist(robot):
    js = robot.joints
    return robot.n == 6 and _spherical_wrist(js) and \
        not any(js[i].is_prismatic for i in (0, 1, 2)) and _is(abs(js[0].alpha), _HP) and \
        _is(js[1].alpha, 0.0) and _is(abs(js[2].alpha), _HP) and abs(js[1].a) > _EPS


def _is_rrp_spherical_wrist(robot):
    js = robot.joints
    return robot.n == 6 and _spherical_wrist(js) and not js[0].is_prismatic and \
        not js[1].is_prismatic and js[2].is_prismatic and \
        all(_is(js[i].a, 0.0) for i in (0, 1, 2)) and _is(abs(js[0].alpha), _HP) and \
        _is(abs(js[1].alpha), _HP) and _is(js[2].alpha, 0.0)


@dataclass(frozen=True)
class Family:
    """One closed form: its name, its kernel's code in :mod:`._analytic_kernels`, its test.

    ``recognize(robot)`` looks only at the DH table (standard convention), never the name.
    """

    name: str
    code: int
    recognize: Callable[[Robot], bool]


#: The closed forms, tried in this order. Adding a family: a kernel and its code in
#: :mod:`._analytic_kernels` (with its branch in ``candidates``), and a row here.
FAMILIES: Tuple[Family, ...] = (
    Family('planar_2r', _ak.PLANAR_2R, _planar(2)),
    Family('planar_3r', _ak.PLANAR_3R, _planar(3)),
    Family('ur', _ak.UR, _is_ur),
    Family('spherical_wrist', _ak.SPHERICAL_WRIST, _is_rrr_spherical_wrist),
    Family('rrp_spherical_wrist', _ak.RRP_SPHERICAL_WRIST, _is_rrp_spherical_wrist),
)
_BY_NAME = {f.name: f for f in FAMILIES}


def family(name: str) -> Family:
    """Return the registered family ``name``; ValueError (listing the names) if unknown."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f'unknown analytic IK family {name!r} (known: '
                         f'{", ".join(_BY_NAME)})') from None


_cache = {}


def structure(robot: Robot) -> Optional[str]:
    """Return the name of the closed form that applies to ``robot``, or None (cached)."""
    key = robot.kernel_pack.tobytes()
    if key not in _cache:
        if len(_cache) > 256:
            _cache.clear()
        _cache[key] = _structure(robot)
    return _cache[key]


def _structure(robot):
    if robot.modified:
        return None
    for f in FAMILIES:
        if f.recognize(robot):
            return f.name
    return None


def solve_analytic(robot: Robot, T_0_end: np.ndarray,
                   seed: Optional[np.ndarray] = None) -> Tuple[Optional[str], List[np.ndarray]]:
    """Return (structure name, list of joint vectors) reaching T_0_end, or (None, []).

    ``T_0_end`` is the end frame (tool, or frame n) in frame 0. Revolute joints are in
    (-pi, pi]. The list may contain near duplicates at singular configurations and answers
    outside the joint limits; :func:`dh_kinematics.ik.solve.solve_ik` shifts them into the
    limits and checks each with FK. ``seed`` fixes the free angle at a wrist singularity.
    """
    kind = structure(robot)
    if kind is None:
        return None, []
    seed = np.zeros(robot.n) if seed is None else np.asarray(seed, dtype=float)
    Q = _ak.candidates(family(kind).code, robot.kernel_pack,
                       np.ascontiguousarray(T_0_end, dtype=float), seed)
    return kind, list(Q)
