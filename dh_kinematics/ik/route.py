"""A robot's closed form, chosen once: the family, the table it solves and the kernels' pack.

:func:`plan_of` returns one frozen :class:`Plan` per robot, the only cache of the closed
forms: what is derived from the DH table (the tables rebuilt from its axes, the family that
applies, a free joint) is kept per table in a :class:`_Route` (at most 256 tables), and the
plan, with the robot's limits, on the robot object (one dict lookup on the hot path); the axes
at q = 0 are kept on the robot object by :func:`.families.axes`. The compiled entry points
take the plan's ``form``.

The route: the families' fastest forms first (the ZYZ wrist, on the table as written or
rebuilt), then each family of :data:`.families.FAMILIES` in order. A DH-table family applies
to the robot's own table, else to the standard table rebuilt from its axes
(:mod:`.canonical`), else to that table rounded to the family's pattern where the arm is
within round-off of it; a geometric family with a DH-table kernel (``TableForm``) takes it on
its rebuilt table where that has the kernel's form. A 7-DOF arm none applies to may have a
free joint: held at any value, the other six form a geometric family's chain.
"""

from functools import cached_property
from typing import List, NamedTuple, Optional, Tuple

import numpy as np

from .canonical import Canonical, canonical_table, ik_pack
from .families import _Geometric, axes_at_zero, FAMILIES, family, Ideal
from ..kernels.ik import ClosedForm, ik_plan, SOURCE
from ..kinematics import end_pose
from ..robot import Robot


class Plan(NamedTuple):
    """A robot's closed form: what every compiled call of it takes.

    ``form``: the kernels' options object (family code, source, pack, the robot's limits,
    the compiled plan). ``free_index``: -1, or a 7-DOF arm's free joint (the family then
    solves the other six with it held). ``table``: the rebuilt table the kernel solves (None:
    the robot's own). ``ideal``: for a robot near the family (a calibrated arm), the ideal
    arm the kernel solves, whose answers Newton's method polishes on the robot's own chain
    (solver ``analytic:<family>+polish``); None where the family applies exactly.
    """

    family: str
    form: ClosedForm
    table: Optional[Canonical]
    free_index: int
    q_mid: np.ndarray
    solver: str
    ideal: Optional[Ideal] = None


#: Values a held joint is tried at: a chain that decomposes at all of them does so for any.
_HELD_VALUES = (0.0, 0.7, -1.9)


class _Route:
    """What the route derives from one DH table, each part computed once when first asked."""

    def __init__(self, robot):
        self.robot = robot
        self._tables = {}

    def table(self, snap=False, reversed=False) -> Optional[Canonical]:
        """Return :func:`.canonical.canonical_table` of the robot (rounded, read from the end)."""
        key = (snap, reversed)
        if key not in self._tables:
            self._tables[key] = canonical_table(self.robot, snap=snap, reversed=reversed)
        return self._tables[key]

    def fitting(self, test, reversed=False) -> Optional[Canonical]:
        """Return the rebuilt table (exact, else rounded) that meets ``test``, or None."""
        for canon in (self.table(False, reversed), self.table(True, reversed)):
            if canon is not None and all(ok for _, ok, _ in test(canon.robot)):
                return canon
        return None

    def rebuilt_for(self, f, fastest=False) -> Optional[Canonical]:
        """Return the rebuilt table DH-table family f (its fastest form) applies to, or None."""
        if isinstance(f.conditions, _Geometric):
            return None
        return self.fitting(f.fastest if fastest else f.conditions)

    def table_form_for(self, f) -> Optional[Canonical]:
        """Return the rebuilt table a geometric family f's DH-table kernel solves, or None."""
        form = f.table
        if form is None:
            return None
        for test in (form.fastest, form.conditions):
            canon = None if test is None else self.fitting(test, form.reversed)
            if canon is not None:
                return canon
        return None

    @cached_property
    def closed_form(self) -> Optional[Tuple[str, np.ndarray, Optional[Canonical]]]:
        """Return (family, kernel pack, rebuilt table or None) of the first that applies."""
        robot = self.robot
        for fastest in (True, False):
            for f in FAMILIES:
                if fastest and f.fastest is None:
                    continue
                if f.recognize(robot, fastest):
                    canon = None if fastest else self.table_form_for(f)
                    if canon is not None:
                        return f.name, ik_pack(robot, canon), canon
                    return f.name, robot.kernel_pack, None
                canon = self.rebuilt_for(f, fastest)
                if canon is not None:
                    return f.name, ik_pack(robot, canon), canon
        return None

    @cached_property
    def near(self) -> Optional[Tuple[str, Ideal]]:
        """Return (family, ideal arm) of the first geometric family the arm is near, or None.

        Only where no family applies exactly and no joint is free (:meth:`free_joint`).
        """
        if self.closed_form is not None or self.free_joint is not None:
            return None
        for f in FAMILIES:
            if isinstance(f.conditions, _Geometric):
                ideal = f.conditions.near(self.robot)
                if ideal is not None:
                    return f.name, ideal
        return None

    @cached_property
    def free_joint(self) -> Optional[Tuple[int, str]]:
        """Return (joint index, family) of a 7-DOF arm's free joint, or None."""
        robot = self.robot
        if self.closed_form is not None or robot.n != 7:
            return None
        for k in sorted(range(robot.n), key=lambda k: abs(k - 3)):     # middle joints first
            for f in FAMILIES:
                cond = f.conditions
                if isinstance(cond, _Geometric) and all(
                        all(ok for _, ok, _ in cond.on_axes(axes_at_zero(robot, k, v)))
                        for v in _HELD_VALUES):
                    return k, f.name
        return None


_routes = {}


def _route(robot) -> _Route:
    """Return the robot's route, once per table (its kernel_pack; at most 256 kept)."""
    key = robot.kernel_pack.tobytes()
    route = _routes.get(key)
    if route is None:
        if len(_routes) > 256:
            _routes.clear()
        route = _routes[key] = _Route(robot)
    return route


def _source(name: str, canon: Optional[Canonical]) -> str:
    """Return what family ``name``'s kernel reads the arm from (``kernels.ik.SOURCES``)."""
    if canon is not None:
        return 'reversed' if canon.reversed else 'rebuilt'
    return 'axes' if isinstance(family(name).conditions, _Geometric) else 'table'


def plan_of(robot: Robot) -> Optional[Plan]:
    """Return the robot's :class:`Plan` (a closed form, or a 7-DOF arm's free joint), or None."""
    try:
        return robot.__dict__['_ik_plan']
    except KeyError:
        pass
    route, name, ideal, plan = _route(robot), None, None, None
    if route.closed_form is not None:
        (name, pack, canon), free = route.closed_form, -1
    elif route.free_joint is not None:
        (free, name), pack, canon = route.free_joint, robot.kernel_pack, None
    elif route.near is not None:
        (name, ideal), pack, canon, free = route.near, robot.kernel_pack, None, -1
    if name is not None:
        source, code = _source(name, canon), family(name).code
        compiled = None
        if source == 'axes' and free < 0:
            compiled = ik_plan(code, pack, robot.n, None if ideal is None else (
                ideal.axes.h, ideal.axes.r, end_pose(robot, np.zeros(robot.n))))
        plan = Plan(name, ClosedForm(code, SOURCE[source], pack, robot.lower, robot.upper,
                                     compiled), canon, free, robot.q_mid,
                    'analytic:' + name + ('' if ideal is None else '+polish'), ideal)
    robot.__dict__['_ik_plan'] = plan
    # solve_closed_form's usual call reads these three in one lookup (a plain tuple: () for
    # no closed form without a held joint)
    # and the seeded answer of a free-joint arm (the free joint held at the seed's value)
    robot.__dict__['_ik_free_call'] = () if plan is None or free < 0 else (
        plan.form, plan.q_mid, plan.solver, free, float(robot.lower[free]),
        float(robot.upper[free]))
    robot.__dict__['_ik_call'] = () if plan is None or free >= 0 else (
        plan.form, plan.q_mid, plan.solver)
    return plan


def structure(robot: Robot) -> Optional[str]:
    """Return the name of the closed form that applies to ``robot``, or None."""
    plan = plan_of(robot)
    return None if plan is None or plan.free_index >= 0 else plan.family


def free_joint_structure(robot: Robot) -> Optional[Tuple[int, str]]:
    """Return (joint index, family) of a 7-DOF arm's free joint, or None.

    With that joint held at any value, the other joints form the family's chain. For the KUKA
    iiwa: joint 3 (index 2), ``wrist_1_2_intersecting`` (axes 1 and 2 meet at the shoulder,
    axes 5, 6, 7 at the wrist, whatever joint 3's value).
    """
    plan = plan_of(robot)
    return None if plan is None or plan.free_index < 0 else (plan.free_index, plan.family)


def closed_form_pack(robot: Robot) -> np.ndarray:
    """Return the model the closed-form kernels take for ``robot`` (its plan's pack).

    ``robot.kernel_pack``, or, where the closed form solves a table rebuilt from the axes
    (:func:`closed_form_table`), that pack with the rebuilt table.
    """
    plan = plan_of(robot)
    return robot.kernel_pack if plan is None else plan.form.packed


def closed_form_table(robot: Robot) -> Optional[Canonical]:
    """Return the rebuilt table (:class:`.canonical.Canonical`) the closed form solves.

    None where it solves the robot's own table (or there is no closed form). A table rounded
    to the family's pattern has ``deviation`` > 0: how far its FK is from the robot's, about
    as far as its answers are from their targets.
    """
    plan = plan_of(robot)
    return None if plan is None else plan.table


def rebuilt_table(robot: Robot, reversed: bool = False) -> Optional[Canonical]:
    """Return the standard DH table rebuilt from a 6R arm's axes (:mod:`.canonical`), or None.

    With ``reversed``: that of the chain read from the end.
    """
    return _route(robot).table(False, reversed)


def rounded_table(robot: Robot, reversed: bool = False) -> Optional[Canonical]:
    """Return the rebuilt table rounded to the families' pattern (:mod:`.canonical`), or None.

    With ``reversed``: that of the chain read from the end.
    """
    return _route(robot).table(True, reversed)


def explain(robot: Robot) -> List[Tuple[str, Optional[str]]]:
    """Return (family, None if it applies else the first requirement the table misses).

    A DH-table family that applies to the table rebuilt from the axes (:mod:`.canonical`),
    not to the robot's own, applies.
    """
    route = _route(robot)
    return [(f.name, None if route.rebuilt_for(f) is not None else f.why_not(robot))
            for f in FAMILIES]
