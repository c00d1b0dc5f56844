"""Closed-form IK, chosen from the DH table's structure (never from the robot's name).

Structures recognised (standard DH; the closed forms are compiled, :mod:`._analytic_kernels`):

* ``planar_2r`` / ``planar_3r``: every alpha_i = 0, all revolute (Spong Example 3.1's elbow
  manipulator): the law of cosines gives elbow up / elbow down; 3R adds the orientation
  phi = theta_123.
* ``ur``: three parallel axes, the UR family's table alpha_1..5 = (90, 0, 0, 90, -90) deg with
  a_4 = a_5 = 0 and d_2 = d_3 = 0 (a shoulder offset a_1 allowed): up to 8 solutions
  (shoulder left/right x wrist up/down x elbow up/down); also with other twists alpha_1,
  alpha_4, alpha_5 and offsets a_4, d_2, d_3 (axes 5 and 6 still meeting).
* ``spherical_wrist``: PUMA-type arms (R R R), alpha_1 = +-90, alpha_2 = 0, alpha_3 = +-90,
  and a spherical wrist: kinematic decoupling, up to 8 solutions; a shoulder offset a_1 (the
  ortho-parallel KUKA / ABB / Fanuc arms) and an elbow offset a_3 are part of it, and so are
  other twists alpha_1, alpha_3 (axis 2 at any angle to axis 1, axis 4 to axis 3) and
  wrists with other twists (axes 4, 5, 6 meeting at other angles: the general wrist of
  ``native/ik_geometric.hpp``).
* ``rrp_spherical_wrist``: Stanford-type arms (R R P, Spong Example 3.5), a_1 = a_2 = a_3 = 0,
  alpha_1, alpha_2 = +-90, alpha_3 = 0, and a spherical wrist: up to 4 arm solutions (two of
  them with d_3 of the other sign, usually outside the stroke) x 2 wrist branches.

The spherical wrist is a_4 = a_5 = 0, d_5 = 0, alpha_4 = +-90, alpha_5 = -alpha_4: the
wrist centre o_c = o_6 - d_6 z_6 (eq. 3.40) fixes the arm joints, and
R_6^3 = R_3^0^T R_6^0 = R_{z,theta4} R_{y,-s theta5} R_{z,theta6} (s = sin alpha_4) gives the
wrist angles as ZYZ Euler angles (eq. 2.27-2.38), both branches. At the wrist singularity
(theta_5 = 0) theta_4 is kept from the seed. With other twists (``spherical_wrist`` only),
R_6^3 = rot(z, theta4) rot(R_x(alpha_4) z, theta5) rot(R_x(alpha_4) R_x(alpha_5) z, theta6)
R_x(alpha_4 + alpha_5): theta_5 from z . rot(h_b, theta5) h_c = z . R_6^3 z (SP4), then
theta_4 and theta_6 (SP1).

Derivation of ``ur`` (z_1 = (s1, -c1, 0) is the common direction of the parallel axes): the
wrist point o_5 = o_6 - d_6 z_6 lies at distance d_4 from the arm plane through o_1, o_5 .
z_1 = d_4 (o_1 = (a_1 c1, a_1 s1, d_1) has o_1 . z_1 = 0, so a shoulder offset a_1 leaves
this as it is), giving theta_1; the z_1-row of R_6^1 is (s5 c6, -s5 s6, c5), giving theta_5
and theta_6; T_4^1 = A_1^-1 T_6^0 A_6^-1 A_5^-1 leaves a planar 2R problem for theta_2, theta_3 and
theta_234 = theta_2 + theta_3 + theta_4.

In these 6R tables a_6 and alpha_6 are free: A_6 = Rot_{z,theta6} Trans_{z,d6} Trans_{x,a6}
Rot_{x,alpha6} (eq. 3.10) ends in a fixed part, which the kernels take with the tool (the
derivations above are for a_6 = alpha_6 = 0, solving for T_0_end (Trans_{x,a6} Rot_{x,alpha6}
T_tool)^-1). A flange written as alpha_6 = 180 deg (the KUKA KR5's table) is the same arm.

A 6R arm whose own table is none of these (Craig's convention, other twist signs, a URDF
import, a tilted base) is tried again on the standard table rebuilt from its axes
(:mod:`.canonical`), then on that table rounded to the family's pattern where the arm is
within 1e-9 of it (a URDF's 10-digit angles); :func:`closed_form_pack` then hands that table
to the kernel (:func:`closed_form_table` says which). The geometric families below serve
what none fits.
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


def _deg(x):
    return f'{math.degrees(x):.6g} deg'


def _cond(text, ok, got):
    """Return a requirement: (what it needs, whether the table meets it, what it has)."""
    return text, bool(ok), got


def _alpha(js, i, v, signed=True):
    a = js[i].alpha
    ok = _is(a, v) if signed else _is(abs(a), abs(v))
    return _cond(f'alpha_{i + 1} = {"" if signed else "+-"}{_deg(v)}', ok, _deg(a))


def _twisted(js, i):
    """Axis i + 2 off axis i + 1 (alpha_{i+1} not 0 or 180 deg), for the general forms."""
    a = js[i].alpha
    return _cond(f'alpha_{i + 1} not 0 or 180 deg', abs(math.sin(a)) > 1e-6, _deg(a))


def _length(js, i, field, zero=True):
    v = getattr(js[i], field)
    return _cond(f'{field}_{i + 1} {"=" if zero else "!="} 0', _is(v, 0.0) if zero else
                 abs(v) > _EPS, f'{v:.6g} m')


def _kinds(js, pattern):
    got = ''.join('P' if j.is_prismatic else 'R' for j in js)[:len(pattern)]
    return _cond(f'joints {pattern}', got == pattern, got)


def _wrist(js, any_twists=False):
    """Spherical wrist: axes 4, 5, 6 through one point (a_4 = a_5 = 0, d_5 = 0, ...).

    a_6 and alpha_6 are free: A_6's fixed part Trans_{x,a_6} Rot_{x,alpha_6} is taken with
    the tool (a flange written as alpha_6 = 180 deg, as in the KUKA KR5's table). The twists
    are alpha_4 = +-90 deg, alpha_5 = -alpha_4 (ZYZ angles), or with ``any_twists`` any that
    keep axis 5 off axes 4 and 6 (the kernel's general wrist).
    """
    head = [_kinds(js[3:], 'RRR'), _length(js, 3, 'a'), _length(js, 4, 'a'),
            _length(js, 4, 'd')]
    if any_twists:
        return head + [_twisted(js, i) for i in (3, 4)]
    return head + [_alpha(js, 3, _HP, signed=False),
                   _cond('alpha_5 = -alpha_4', _is(js[4].alpha, -js[3].alpha),
                         _deg(js[4].alpha))]


def _n(robot, n):
    return [_cond('standard DH', not robot.modified, robot.convention),
            _cond(f'{n} joints', robot.n == n, str(robot.n))]


def _planar(n):
    def conditions(robot):
        head = _n(robot, n)
        if not all(ok for _, ok, _ in head):
            return head
        js = robot.joints
        return head + [_kinds(js, 'R' * n)] + [_alpha(js, i, 0.0) for i in range(n)] + \
            [_length(js, i, 'a', zero=False) for i in range(2)]
    return conditions


def _ur(robot, exact=False):
    """Axes 2, 3, 4 parallel (alpha_2 = alpha_3 = 0) and axes 5, 6 meeting (a_5 = 0).

    ``exact``: the UR table's own pattern (alpha_1 = alpha_4 = 90, alpha_5 = -90 deg, a_4 =
    d_2 = d_3 = 0), the kernel's fastest form; otherwise any twists alpha_1, alpha_4, alpha_5
    that keep axis 2 off axis 1 and axis 5 off axes 4 and 6, and any a_4, d_2, d_3.
    """
    head = _n(robot, 6)
    if not all(ok for _, ok, _ in head):
        return head
    js = robot.joints
    head = head + [_kinds(js, 'RRRRRR'), _alpha(js, 1, 0.0), _alpha(js, 2, 0.0),
                   _length(js, 4, 'a')]
    if exact:
        return head + [_alpha(js, 0, _HP), _alpha(js, 3, _HP), _alpha(js, 4, -_HP),
                       _length(js, 3, 'a')] + [_length(js, i, 'd') for i in (1, 2)]
    return head + [_twisted(js, i) for i in (0, 3, 4)]


def _ur_exact(robot):
    """Return ur's conditions for the UR table's own pattern (its fastest form)."""
    return _ur(robot, exact=True)


def _rrr_spherical_wrist(robot, zyz=False):
    head = _n(robot, 6)
    if not all(ok for _, ok, _ in head):
        return head
    js = robot.joints
    head = head + [_kinds(js, 'RRR'), _alpha(js, 1, 0.0), _length(js, 1, 'a', zero=False)]
    if zyz:
        return head + [_alpha(js, 0, _HP, signed=False), _alpha(js, 2, _HP, signed=False)] + \
            _wrist(js)
    return head + [_twisted(js, i) for i in (0, 2)] + _wrist(js, any_twists=True)


def _rrr_spherical_zyz_wrist(robot):
    """Return spherical_wrist's conditions for its ZYZ wrist (alpha_5 = -alpha_4 = +-90 deg)."""
    return _rrr_spherical_wrist(robot, zyz=True)


def _shoulder_wrist(robot, zyz=False):
    """Axes 1 and 2 meeting (a_1 = 0, alpha_1 not 0 or 180 deg) and a spherical wrist.

    The table form of ``wrist_1_2_intersecting`` (``native/ik_analytic.hpp``'s
    ``shoulder_wrist``): links 2 and 3 with any offsets and twists; ``zyz``: its ZYZ wrist.
    """
    head = _n(robot, 6)
    if not all(ok for _, ok, _ in head):
        return head
    js = robot.joints
    return head + [_kinds(js, 'RRR'), _length(js, 0, 'a'), _twisted(js, 0)] + \
        _wrist(js, any_twists=not zyz)


def _shoulder_zyz_wrist(robot):
    """Return the shoulder-point table form's conditions for its ZYZ wrist."""
    return _shoulder_wrist(robot, zyz=True)


def _rrp_spherical_wrist(robot):
    head = _n(robot, 6)
    if not all(ok for _, ok, _ in head):
        return head
    js = robot.joints
    return head + [_kinds(js, 'RRP')] + [_length(js, i, 'a') for i in range(3)] + \
        [_alpha(js, 0, _HP, signed=False), _alpha(js, 1, _HP, signed=False),
         _alpha(js, 2, 0.0)] + _wrist(js)


# -- geometric families: where the joint axes are at q = 0, whatever the table's convention ----

#: Axes closer than this (metres; radians for directions) count as meeting / parallel.
GEOMETRY_TOL = 1e-9


@dataclass(frozen=True)
class Axes:
    """The joint axes at q = 0 in frame 0: unit directions h (n, 3), points r (n, 3) on them."""

    h: np.ndarray
    r: np.ndarray
    kinds: str


def axes_at_zero(robot: Robot, held: Optional[int] = None, value: float = 0.0) -> Axes:
    """Return the joint axes at q = 0: z_{i-1} through o_{i-1} (standard), z_i through o_i.

    With ``held``: the axes of the other joints where joint ``held`` has ``value`` (the chain
    they form with that joint fixed, as in ``native/ik_geometric.hpp``'s ``chain_of``).
    """
    from ..kinematics import forward_kinematics
    q = np.zeros(robot.n)
    if held is not None:
        q[held] = value
    F = forward_kinematics(robot, q)
    off = 1 if robot.modified else 0
    idx = [i + off for i in range(robot.n) if i != held]
    kinds = [j for i, j in enumerate(robot.joints) if i != held]
    return Axes(F[idx, :3, 2], F[idx, :3, 3],
                ''.join('P' if j.is_prismatic else 'R' for j in kinds))


def _sin(ax, i, j):
    return float(np.linalg.norm(np.cross(ax.h[i], ax.h[j])))


def _to_axis(ax, k, point):
    """Return the distance of ``point`` from the line of axis k."""
    w = point - ax.r[k]
    return float(np.linalg.norm(w - np.dot(w, ax.h[k]) * ax.h[k]))


def _gap(ax, i, j):
    """Distance between axis lines i and j (for parallel lines, between the lines)."""
    n = np.cross(ax.h[i], ax.h[j])
    if np.linalg.norm(n) < GEOMETRY_TOL:
        return _to_axis(ax, i, ax.r[j])
    return float(abs(np.dot(ax.r[j] - ax.r[i], n)) / np.linalg.norm(n))


def _meet(ax, i, j):
    """Return the point where axes i and j meet (their closest points' midpoint)."""
    b, w = np.dot(ax.h[i], ax.h[j]), ax.r[i] - ax.r[j]
    d, e = np.dot(ax.h[i], w), np.dot(ax.h[j], w)
    s, t = (b * e - d) / (1 - b * b), (e - b * d) / (1 - b * b)
    return 0.5 * (ax.r[i] + s * ax.h[i] + ax.r[j] + t * ax.h[j])


def _angle(x):
    return f'{math.degrees(math.asin(min(1.0, x))):.3g} deg apart'


def _parallel(ax, *ids):
    i = ids[0]
    worst = max(_sin(ax, i, j) for j in ids[1:])
    names = ', '.join(str(k + 1) for k in ids)
    return _cond(f'axes {names} parallel', worst < GEOMETRY_TOL, _angle(worst))


def _not_parallel(ax, i, j):
    x = _sin(ax, i, j)
    return _cond(f'axes {i + 1} and {j + 1} not parallel', x > 1e-6, _angle(x))


def _across(ax, i, j):
    x = abs(float(np.dot(ax.h[i], ax.h[j])))
    return _cond(f'axis {j + 1} at right angles to axis {i + 1}', x < GEOMETRY_TOL,
                 f'{math.degrees(math.acos(min(1.0, x))):.6g} deg')


def _intersect(ax, i, j):
    if _sin(ax, i, j) < 1e-6:
        return _cond(f'axes {i + 1} and {j + 1} meet', False, 'parallel axes')
    g = _gap(ax, i, j)
    return _cond(f'axes {i + 1} and {j + 1} meet', g < GEOMETRY_TOL, f'{g:.3g} m apart')


def _meet3(ax, i, j, k):
    """Axes i, j, k through one point (a spherical wrist)."""
    head = [_not_parallel(ax, i, j), _not_parallel(ax, j, k), _intersect(ax, i, j)]
    if not all(ok for _, ok, _ in head):
        return head
    g = _to_axis(ax, k, _meet(ax, i, j))
    what = ' (spherical wrist)' if i == 3 else ''
    return head + [_cond(f'axes {i + 1}, {j + 1}, {k + 1} meet at one point{what}',
                         g < GEOMETRY_TOL, f'axis {k + 1} passes {g:.3g} m from the meeting '
                         f'point of {i + 1} and {j + 1}')]


class _Geometric:
    """A geometric family's conditions: n joints of the given kinds, then ``test(axes)``.

    Called with a robot (its axes at q = 0), or through :meth:`on_axes` with the axes of a
    chain with one joint held (:func:`free_joint_structure`).
    """

    def __init__(self, n, kinds, test):
        self.n, self.kinds, self.test = n, kinds, test

    def __call__(self, robot):
        if robot.n != self.n:
            return [_cond(f'{self.n} joints', False, str(robot.n))]
        return self.on_axes(_cached(_axes_cache, robot, axes_at_zero))

    def on_axes(self, ax):
        """Return the conditions on the axes of an n-joint chain."""
        head = [_cond(f'{self.n} joints', len(ax.kinds) == self.n, str(len(ax.kinds)))]
        if not head[0][1]:
            return head
        ok = all(k == '?' or k == a for k, a in zip(self.kinds, ax.kinds))
        head.append(_cond(f'joints {self.kinds}', ok, ax.kinds))
        return head if not ok else head + self.test(ax)


def _off_axis(ax, k, point, what):
    """Axis k misses ``point`` (else turning it does not move the point: no solution)."""
    g = _to_axis(ax, k, point)
    return _cond(f'axis {k + 1} off the {what}', g > 1e-6, f'{g:.3g} m from it')


def _wrist_2_3(ax):
    head = [_not_parallel(ax, 0, 1), _parallel(ax, 1, 2)] + _meet3(ax, 3, 4, 5)
    if not all(ok for _, ok, _ in head):
        return head
    return head + [_off_axis(ax, 2, _meet(ax, 3, 4), 'wrist centre')]


def _wrist_1_2(ax):
    head = [_intersect(ax, 0, 1)] + _meet3(ax, 3, 4, 5)
    if not all(ok for _, ok, _ in head) or ax.kinds[2] == 'P':
        return head
    return head + [_off_axis(ax, 2, _meet(ax, 0, 1), 'shoulder point (axes 1 and 2)')]


def _three_parallel(ax):
    head = [_not_parallel(ax, 0, 1), _parallel(ax, 1, 2, 3), _not_parallel(ax, 1, 4),
            _intersect(ax, 4, 5)]
    if not all(ok for _, ok, _ in head):
        return head
    return head + [_off_axis(ax, 2, ax.r[3], 'axis 4')]


def _base_wrist_4_5(ax):
    """Return wrist_2_3_parallel's conditions read from the end: axes 1, 2, 3 meet, 4 || 5."""
    head = _meet3(ax, 0, 1, 2) + [_parallel(ax, 3, 4), _not_parallel(ax, 4, 5)]
    if not all(ok for _, ok, _ in head):
        return head
    return head + [_off_axis(ax, 3, _meet(ax, 0, 1), 'meeting point of axes 1, 2, 3')]


def _base_wrist_5_6(ax):
    """Return wrist_1_2_intersecting's conditions read from the end: 1, 2, 3 meet, 5 and 6 meet."""
    head = _meet3(ax, 0, 1, 2) + [_intersect(ax, 4, 5)]
    if not all(ok for _, ok, _ in head) or ax.kinds[3] == 'P':
        return head
    return head + [_off_axis(ax, 3, _meet(ax, 4, 5), 'meeting point of axes 5 and 6')]


def _wrist_general(ax):
    """Return Pieper's condition alone: axes 4, 5, 6 meet; axis 1 not parallel to axis 2."""
    head = [_not_parallel(ax, 0, 1)] + _meet3(ax, 3, 4, 5)
    if not all(ok for _, ok, _ in head):
        return head
    return head + [_off_axis(ax, 2, _meet(ax, 3, 4), 'wrist centre')]


def _det(ax):
    d = abs(float(np.linalg.det(ax.h[:3])))
    return [_cond('axes 1, 2, 3 independent', d > 1e-6, f'det {d:.3g}')]


@dataclass(frozen=True)
class TableForm:
    """A geometric family's DH-table kernel, on the table rebuilt from the arm's axes.

    ``conditions`` (and its ``fastest`` form's) are those the rebuilt table must meet; with
    ``reversed``, the table of the chain read from the end (:mod:`.canonical`). The kernel is
    the one ``native/ik_analytic.hpp``'s ``dh_candidates`` runs for the family's code.
    """

    conditions: Callable[[Robot], List[Tuple[str, bool, str]]]
    fastest: Optional[Callable[[Robot], List[Tuple[str, bool, str]]]] = None
    reversed: bool = False


@dataclass(frozen=True)
class Family:
    """One closed form: its name, its kernel's code in :mod:`._analytic_kernels`, its test.

    ``conditions(robot)`` lists what the family needs of the DH table, never of the name:
    (requirement, met, what the table has) triples; the family applies when all are met.
    """

    name: str
    code: int
    conditions: Callable[[Robot], List[Tuple[str, bool, str]]]
    #: the conditions of the kernel's fastest form, tried on every table first (or None)
    fastest: Optional[Callable[[Robot], List[Tuple[str, bool, str]]]] = None
    #: a geometric family's arms whose rebuilt table has this form take its DH-table kernel
    table: Optional[TableForm] = None

    def recognize(self, robot: Robot, fastest: bool = False) -> bool:
        """Whether the family's closed form (with ``fastest``, its fastest form) applies."""
        return all(ok for _, ok, _ in (self.fastest if fastest else self.conditions)(robot))

    def why_not(self, robot: Robot) -> Optional[str]:
        """Return the first requirement the table misses (``needs a_5 = 0 (has 0.05 m)``)."""
        for text, ok, got in self.conditions(robot):
            if not ok:
                return f'needs {text} (has {got})'
        return None


#: The closed forms, tried in this order. Adding a family: a kernel and its code in
#: :mod:`._analytic_kernels` (with its branch in ``candidates``), and a row here.
FAMILIES: Tuple[Family, ...] = (
    Family('planar_2r', _ak.PLANAR_2R, _planar(2)),
    Family('planar_3r', _ak.PLANAR_3R, _planar(3)),
    Family('ur', _ak.UR, _ur, _ur_exact),
    Family('spherical_wrist', _ak.SPHERICAL_WRIST, _rrr_spherical_wrist,
           _rrr_spherical_zyz_wrist),
    Family('rrp_spherical_wrist', _ak.RRP_SPHERICAL_WRIST, _rrp_spherical_wrist),
    # geometric: from the axes at q = 0, for any convention, signs and offsets
    Family('wrist_2_3_parallel', _ak.WRIST_2_3_PARALLEL, _Geometric(6, 'RRRRRR', _wrist_2_3)),
    Family('wrist_1_2_intersecting', _ak.WRIST_1_2_INTERSECTING,
           _Geometric(6, 'RR?RRR', _wrist_1_2),
           table=TableForm(_shoulder_wrist, _shoulder_zyz_wrist)),
    Family('three_parallel', _ak.THREE_PARALLEL, _Geometric(6, 'RRRRRR', _three_parallel)),
    # read from the end: wrist_2_3_parallel's and wrist_1_2_intersecting's arms
    Family('base_wrist_4_5_parallel', _ak.BASE_WRIST_4_5_PARALLEL,
           _Geometric(6, 'RRRRRR', _base_wrist_4_5),
           table=TableForm(_rrr_spherical_wrist, _rrr_spherical_zyz_wrist, reversed=True)),
    Family('base_wrist_5_6_intersecting', _ak.BASE_WRIST_5_6_INTERSECTING,
           _Geometric(6, 'RRR?RR', _base_wrist_5_6),
           table=TableForm(_shoulder_wrist, _shoulder_zyz_wrist, reversed=True)),
    # Pieper's general case last among the 6R wrists: its root search costs more
    Family('wrist_general', _ak.WRIST_GENERAL, _Geometric(6, 'RRRRRR', _wrist_general)),
    Family('scara', _ak.SCARA, _Geometric(4, 'RRPR', lambda ax: [_parallel(ax, 0, 1, 2, 3)])),
    Family('cylindrical', _ak.CYLINDRICAL, _Geometric(3, 'RPP', lambda ax: [
        _parallel(ax, 0, 1), _across(ax, 0, 2)])),
    Family('cartesian', _ak.CARTESIAN, _Geometric(3, 'PPP', _det)),
)
_BY_NAME = {f.name: f for f in FAMILIES}


def family(name: str) -> Family:
    """Return the registered family ``name``; ValueError (listing the names) if unknown."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f'unknown analytic IK family {name!r} (known: '
                         f'{", ".join(_BY_NAME)})') from None


def _cached(cache, robot, compute):
    """Return compute(robot), once per robot object and once per table.

    The model is immutable, so the answer is kept on the object (one dict lookup for the hot
    path), and by table (its kernel_pack; at most 256 kept) for equal models loaded again.
    """
    attr = '_cached_' + compute.__name__
    try:
        return robot.__dict__[attr]
    except KeyError:
        pass
    key = robot.kernel_pack.tobytes()
    if key not in cache:
        if len(cache) > 256:
            cache.clear()
        cache[key] = compute(robot)
    robot.__dict__[attr] = cache[key]
    return cache[key]


_cache, _axes_cache, _canonical_cache, _rounded_cache = {}, {}, {}, {}
_reversed_cache, _reversed_rounded_cache = {}, {}


def structure(robot: Robot) -> Optional[str]:
    """Return the name of the closed form that applies to ``robot``, or None (cached)."""
    route = _cached(_cache, robot, _closed_form_route)
    return None if route is None else route[0]


def closed_form_pack(robot: Robot) -> np.ndarray:
    """Return the model the closed-form kernels take for ``robot`` (its structure's).

    ``robot.kernel_pack``, or, where the closed form solves a table rebuilt from the axes
    (:mod:`.canonical`; :func:`closed_form_table`), that pack with the rebuilt table.
    """
    route = _cached(_cache, robot, _closed_form_route)
    return robot.kernel_pack if route is None else route[1]


def closed_form_table(robot: Robot):
    """Return the rebuilt table (:class:`.canonical.Canonical`) the closed form solves.

    None where it solves the robot's own table (or there is no closed form). A table rounded
    to the family's pattern has ``deviation`` > 0: how far its FK is from the robot's, about
    as far as its answers are from their targets.
    """
    route = _cached(_cache, robot, _closed_form_route)
    return None if route is None else route[2]


def rebuilt_table(robot: Robot, reversed: bool = False):
    """Return the standard DH table rebuilt from a 6R arm's axes (:mod:`.canonical`), or None.

    With ``reversed``: that of the chain read from the end.
    """
    from .canonical import canonical_table

    def canonical_table_reversed(r):
        return canonical_table(r, reversed=True)
    if reversed:
        return _cached(_reversed_cache, robot, canonical_table_reversed)
    return _cached(_canonical_cache, robot, canonical_table)


def rounded_table(robot: Robot, reversed: bool = False):
    """Return the rebuilt table rounded to the families' pattern (:mod:`.canonical`), or None.

    With ``reversed``: that of the chain read from the end.
    """
    from .canonical import canonical_table

    def canonical_table_rounded(r):
        return canonical_table(r, snap=True)

    def canonical_table_reversed_rounded(r):
        return canonical_table(r, snap=True, reversed=True)
    if reversed:
        return _cached(_reversed_rounded_cache, robot, canonical_table_reversed_rounded)
    return _cached(_rounded_cache, robot, canonical_table_rounded)


#: Values a held joint is tried at: a chain that decomposes at all of them does so for any.
_HELD_VALUES = (0.0, 0.7, -1.9)
_free_cache = {}


def free_joint_structure(robot: Robot) -> Optional[Tuple[int, str]]:
    """Return (joint index, family) of a 7-DOF arm's free joint, or None; cached.

    With that joint held at any value, the other joints form the family's chain.

    For the KUKA iiwa: joint 3 (index 2), ``wrist_1_2_intersecting`` (axes 1 and 2 meet at
    the shoulder, axes 5, 6, 7 at the wrist, whatever joint 3's value).
    """
    return _cached(_free_cache, robot, _free_structure)


def _free_structure(robot):
    if structure(robot) is not None or robot.n != 7:
        return None
    for k in sorted(range(robot.n), key=lambda k: abs(k - 3)):     # middle joints first
        for f in FAMILIES:
            cond = f.conditions
            if isinstance(cond, _Geometric) and all(
                    all(ok for _, ok, _ in cond.on_axes(axes_at_zero(robot, k, v)))
                    for v in _HELD_VALUES):
                return k, f.name
    return None


def _fitting(robot, test, reversed=False):
    """Return the robot's rebuilt table that meets ``test`` (conditions), or None.

    The exact one, else the one rounded to the families' pattern (an arm within round-off
    of it); with ``reversed``, those of the chain read from the end.
    """
    for canon in (rebuilt_table(robot, reversed), rounded_table(robot, reversed)):
        if canon is not None and all(ok for _, ok, _ in test(canon.robot)):
            return canon
    return None


def _rebuilt_for(f, robot, fastest=False):
    """Return the table rebuilt from the robot's axes that DH-table family f applies to.

    None where neither the exact nor the rounded one fits. With ``fastest``, to f's fastest
    form.
    """
    if isinstance(f.conditions, _Geometric):
        return None
    return _fitting(robot, f.fastest if fastest else f.conditions)


def _table_form_for(f, robot):
    """Return the rebuilt table a geometric family f's DH-table kernel solves, or None.

    For a robot f recognises: its fastest form on the exact then the rounded table, then its
    other forms.
    """
    form = f.table
    if form is None:
        return None
    for test in (form.fastest, form.conditions):
        canon = None if test is None else _fitting(robot, test, form.reversed)
        if canon is not None:
            return canon
    return None


def _applies_rebuilt(f, robot):
    """Whether DH-table family f applies to a table rebuilt from the robot's axes."""
    return _rebuilt_for(f, robot) is not None


def explain(robot: Robot) -> List[Tuple[str, Optional[str]]]:
    """Return (family, None if it applies else the first requirement the table misses).

    A DH-table family that applies to the table rebuilt from the axes (:mod:`.canonical`),
    not to the robot's own, applies.
    """
    return [(f.name, None if _applies_rebuilt(f, robot) else f.why_not(robot))
            for f in FAMILIES]


def _closed_form_route(robot):
    """Return (family name, kernel pack, rebuilt table or None) of the first that applies.

    The families' fastest forms first (the ZYZ wrist, on the table as written or rebuilt),
    then each family in order.
    """
    from .canonical import ik_pack
    for fastest in (True, False):
        for f in FAMILIES:
            if fastest and f.fastest is None:
                continue
            if f.recognize(robot, fastest):
                canon = None if fastest else _table_form_for(f, robot)
                if canon is not None:
                    return f.name, ik_pack(robot, canon), canon
                return f.name, robot.kernel_pack, None
            canon = _rebuilt_for(f, robot, fastest)
            if canon is not None:
                return f.name, ik_pack(robot, canon), canon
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
    Q = _ak.candidates(family(kind).code, closed_form_pack(robot),
                       np.ascontiguousarray(T_0_end, dtype=float), seed)
    return kind, list(Q)
