"""The closed forms' recognizers: the joint axes' geometry, one row per family.

What each family needs is a list of conditions on the joint axes at q = 0 (which axes are
parallel, which meet at a point: for any convention, signs and offsets of the table);
:data:`FAMILIES` pairs each with its kernel's row in the extension's table
(``kernels.ik.FAMILIES``). :mod:`.route` chooses a robot's family once. The derivations are in
``docs/closed_forms.md``.
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple

import numpy as np

from ..axes import Axes, axes, axes_at_zero  # noqa: F401 -- the families' input
from ..geometry import (distance_to_line, DISTINCT_TOL, foot, GEOMETRY_TOL,
                        line_gap, meeting_point, NEAR_ANGLE, NEAR_OFFSET, nearest_to_lines,
                        sin_between, unit)
from ..kernels.ik import FAMILIES as _FAMILY_ROWS
from ..robot import Robot


def _cond(text, ok, got):
    """Return a requirement: (what it needs, whether the arm meets it, what it has)."""
    return text, bool(ok), got


def _sin(ax, i, j):
    return sin_between(ax.h[i], ax.h[j])


def _to_axis(ax, k, point):
    """Return the distance of ``point`` from the line of axis k."""
    return distance_to_line(point, ax.r[k], ax.h[k])


def _gap(ax, i, j):
    """Distance between axis lines i and j (for parallel lines, between the lines)."""
    return line_gap(ax.r[i], ax.h[i], ax.r[j], ax.h[j])


def _meeting(ax, i, j):
    """Return the point where axes i and j meet (their closest points' midpoint)."""
    return meeting_point(ax.r[i], ax.h[i], ax.r[j], ax.h[j])


def _angle(x):
    return f'{math.degrees(math.asin(min(1.0, x))):.3g} deg apart'


def _parallel(ax, *ids):
    i = ids[0]
    worst = max(_sin(ax, i, j) for j in ids[1:])
    names = ', '.join(str(k + 1) for k in ids)
    return _cond(f'axes {names} parallel', worst < GEOMETRY_TOL, _angle(worst))


def _not_parallel(ax, i, j):
    x = _sin(ax, i, j)
    return _cond(f'axes {i + 1} and {j + 1} not parallel', x > DISTINCT_TOL, _angle(x))


def _across(ax, i, j):
    x = abs(float(np.dot(ax.h[i], ax.h[j])))
    return _cond(f'axis {j + 1} at right angles to axis {i + 1}', x < GEOMETRY_TOL,
                 f'{math.degrees(math.acos(min(1.0, x))):.6g} deg')


def _intersect(ax, i, j):
    if _sin(ax, i, j) < DISTINCT_TOL:
        return _cond(f'axes {i + 1} and {j + 1} meet', False, 'parallel axes')
    g = _gap(ax, i, j)
    return _cond(f'axes {i + 1} and {j + 1} meet', g < GEOMETRY_TOL, f'{g:.3g} m apart')


def _meet3(ax, i, j, k):
    """Axes i, j, k through one point (a spherical wrist)."""
    head = [_not_parallel(ax, i, j), _not_parallel(ax, j, k), _intersect(ax, i, j)]
    if not all(ok for _, ok, _ in head):
        return head
    g = _to_axis(ax, k, _meeting(ax, i, j))
    what = ' (spherical wrist)' if i == 3 else ''
    return head + [_cond(f'axes {i + 1}, {j + 1}, {k + 1} meet at one point{what}',
                         g < GEOMETRY_TOL, f'axis {k + 1} passes {g:.3g} m from the meeting '
                         f'point of {i + 1} and {j + 1}')]


@dataclass(frozen=True)
class Pattern:
    """A geometric family's exact structure: groups of axes parallel, groups through a point.

    Joint indices from 0; ``test`` of the family holds for an arm with this structure (and
    its non-degeneracy conditions).
    """

    parallel: Tuple[Tuple[int, ...], ...] = ()
    meeting: Tuple[Tuple[int, ...], ...] = ()


@dataclass(frozen=True)
class Ideal:
    """An arm's axes projected onto a family's :class:`Pattern`, and how far they moved.

    ``angle``: the largest angle (rad) a direction turned; ``offset``: the farthest (m) a
    line moved to pass through its group's point.
    """

    axes: Axes
    angle: float
    offset: float


def anchored(ax: Axes) -> Axes:
    """Return the same lines with each point r_i the foot of r_{i-1}'s on axis i.

    Frames of a table read from nearly parallel axes lie far along them (a calibrated UR's
    d_2 = -58 m); the feet stay on the arm, so turning a line about its point moves it there
    by the angle times the arm's size, not the far frame's distance.
    """
    r = ax.r.copy()
    r[0] = foot(np.zeros(3), ax.r[0], ax.h[0])
    for i in range(1, len(r)):
        r[i] = foot(r[i - 1], ax.r[i], ax.h[i])
    return Axes(ax.h, r, ax.kinds)


def projected(ax: Axes, pattern: Pattern) -> Ideal:
    """Return the ideal arm of ``ax`` on ``pattern`` (its axes :func:`anchored` first).

    Each parallel group takes the sign-aligned mean direction, each line turning about its
    point; then each meeting group's lines move across themselves to the point nearest them
    all (least squares). The end frame at q = 0 is the arm's own.
    """
    ax = anchored(ax)
    h, r = ax.h.copy(), ax.r.copy()
    angle = offset = 0.0
    for group in pattern.parallel:
        signs = [1.0 if h[i] @ h[group[0]] >= 0.0 else -1.0 for i in group]
        u = unit(sum(sg * h[i] for sg, i in zip(signs, group)))
        for sg, i in zip(signs, group):
            angle = max(angle, math.asin(min(1.0, sin_between(h[i], sg * u))))
            h[i] = sg * u
    for group in pattern.meeting:
        c = nearest_to_lines(r[list(group)], h[list(group)])
        for i in group:
            move = (c - r[i]) - np.dot(c - r[i], h[i]) * h[i]
            offset = max(offset, float(np.linalg.norm(move)))
            r[i] = r[i] + move
    return Ideal(Axes(h, r, ax.kinds), angle, offset)


class _Geometric:
    """A geometric family's conditions: n joints of the given kinds, then ``test(axes)``.

    Called with a robot (its axes at q = 0), or through :meth:`on_axes` with the axes of a
    chain with one joint held (:func:`free_joint_structure`). ``pattern``: the structure
    :meth:`near` projects an arm onto (None: the family takes no arm near it).
    """

    def __init__(self, n, kinds, test, pattern=None):
        self.n, self.kinds, self.test, self.pattern = n, kinds, test, pattern

    def near(self, robot) -> Optional[Ideal]:
        """Return the robot's ideal arm on the family, if it is near it (NEAR_ANGLE/OFFSET)."""
        if self.pattern is None or robot.n != self.n:
            return None
        ideal = projected(axes(robot), self.pattern)
        if ideal.angle > NEAR_ANGLE or ideal.offset > NEAR_OFFSET or \
                not all(ok for _, ok, _ in self.on_axes(ideal.axes)):
            return None
        return ideal

    def __call__(self, robot):
        if robot.n != self.n:
            return [_cond(f'{self.n} joints', False, str(robot.n))]
        return self.on_axes(axes(robot))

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
    return _cond(f'axis {k + 1} off the {what}', g > DISTINCT_TOL, f'{g:.3g} m from it')


def _independent(ax, *ids):
    d = abs(float(np.linalg.det(ax.h[list(ids)])))
    names = ', '.join(str(k + 1) for k in ids)
    return _cond(f'axes {names} independent', d > DISTINCT_TOL, f'det {d:.3g}')


def _meet(ax, *ids):
    return _intersect(ax, *ids) if len(ids) == 2 else _meet3(ax, *ids)


#: The conditions of the family table's rows (``native/ik/families.hpp``), by their verb.
_VERBS = {'parallel': _parallel, 'not_parallel': _not_parallel, 'meet': _meet,
          'across': _across, 'independent': _independent}


def _point(ax, where):
    """Return the point an ``off`` condition names: ``end``, axis A's point, or where A, B meet."""
    if where == ('end',):
        return ax.end
    ids = [int(w) - 1 for w in where]
    return ax.r[ids[0]] if len(ids) == 1 else _meeting(ax, *ids)


def conditions_of(spec: str):
    """Return ``test(axes)`` -> the condition triples of a table row's ``conditions`` text.

    The grammar is the table's (``native/ik/families.hpp``): conditions apart by ``;``, each a
    verb and axes from 1; ``off K at P: what`` is checked once the conditions before it hold,
    and only of a revolute joint K. Also returns the row's :class:`Pattern` (its parallel and
    meeting groups), for arms near it.
    """
    parsed, parallel, meeting = [], [], []
    for part in spec.split(';'):
        head, _, what = part.partition(':')
        words = head.split()
        if words[0] == 'off':
            parsed.append(('off', int(words[1]) - 1, tuple(words[3:]), what.strip()))
            continue
        if words[0] not in _VERBS:
            raise ValueError(f'family table: unknown condition {part.strip()!r}')
        ids = tuple(int(w) - 1 for w in words[1:])
        parsed.append((words[0], ids))
        {'parallel': parallel, 'meet': meeting}.get(words[0], []).append(ids)

    def test(ax):
        out = []
        for verb, *args in parsed:
            if verb != 'off':
                out += _as_list(_VERBS[verb](ax, *args[0]))
            elif all(ok for _, ok, _ in out) and ax.kinds[args[0]] == 'R':
                k, where, what = args
                out.append(_off_axis(ax, k, _point(ax, where), what))
        return out

    return test, Pattern(tuple(parallel), tuple(meeting))


def _as_list(c):
    return c if isinstance(c, list) else [c]


@dataclass(frozen=True)
class Family:
    """One closed form: its name (a row of the extension's family table) and its conditions.

    ``conditions(robot)`` lists what the family needs of the arm's axes, never of its name:
    (requirement, met, what the arm has) triples; the family applies when all are met.
    ``code`` is its kernel's, the table row's.
    """

    name: str
    code: int
    conditions: _Geometric

    def recognize(self, robot: Robot) -> bool:
        """Whether the family's closed form applies to ``robot``."""
        return all(ok for _, ok, _ in self.conditions(robot))

    def why_not(self, robot: Robot) -> Optional[str]:
        """Return the first requirement the arm misses (``needs axes 2, 3 parallel (has ...)``)."""
        for text, ok, got in self.conditions(robot):
            if not ok:
                return f'needs {text} (has {got})'
        return None


def _family(name, code, joints, kinds, conditions, near):
    test, pattern = conditions_of(conditions)
    return Family(name, code, _Geometric(joints, kinds, test, pattern if near else None))


#: The closed forms, tried in this order: the rows of the extension's family table
#: (``kernels.ik.FAMILIES``, ``native/ik/families.hpp``), each with its recognizer. Adding a
#: family: its kernel's file and its row there, and a test.
FAMILIES: Tuple[Family, ...] = tuple(_family(*row) for row in _FAMILY_ROWS)
_BY_NAME = {f.name: f for f in FAMILIES}


def family(name: str) -> Family:
    """Return the registered family ``name``; ValueError (listing the names) if unknown."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f'unknown analytic IK family {name!r} (known: '
                         f'{", ".join(_BY_NAME)})') from None
