"""A robot's closed form, chosen once: the family and its compiled plan.

:func:`plan_of` returns one frozen :class:`Plan` per robot, the only cache of the closed
forms: what is derived from the DH table (the family that applies, an arm near one, a free
joint) is kept per table in a :class:`_Route` (at most 256 tables), and the plan, with the
robot's limits, on the robot object (one dict lookup on the hot path); the axes at q = 0 are
kept on the robot object by :func:`.families.axes`. The compiled entry points take the
plan's ``form``.

The route: each family of :data:`.families.FAMILIES` in order, recognized from the joint axes
at q = 0 (any convention, signs and offsets); where none applies exactly, the first the arm
is near (a calibrated arm: its ideal arm is solved and each answer polished on the robot's
own chain); a 7-DOF arm none applies to may have a free joint: held at any value, the other
six form a family's chain.
"""

from functools import cached_property
from typing import List, NamedTuple, Optional, Tuple

import numpy as np

from .families import axes_at_zero, FAMILIES, family, Ideal
from ..kernels.ik import ClosedForm, ik_plan
from ..kinematics import end_pose
from ..robot import Robot


class Plan(NamedTuple):
    """A robot's closed form: what every compiled call of it takes.

    ``form``: the kernels' options object (family code, pack, the robot's limits, the
    compiled plan). ``free_index``: -1, or a 7-DOF arm's free joint (the family then solves
    the other six with it held). ``ideal``: for a robot near the family (a calibrated arm),
    the ideal arm the kernel solves, whose answers Newton's method polishes on the robot's own
    chain (solver ``analytic:<family>+polish``); None where the family applies exactly.
    """

    family: str
    form: ClosedForm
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

    @cached_property
    def closed_form(self) -> Optional[str]:
        """Return the name of the first family that applies, or None."""
        for f in FAMILIES:
            if f.recognize(self.robot):
                return f.name
        return None

    @cached_property
    def near(self) -> Optional[Tuple[str, Ideal]]:
        """Return (family, ideal arm) of the first family the arm is near, or None.

        Only where no family applies exactly and no joint is free (:meth:`free_joint`).
        """
        if self.closed_form is not None or self.free_joint is not None:
            return None
        for f in FAMILIES:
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
                if all(all(ok for _, ok, _ in f.conditions.on_axes(axes_at_zero(robot, k, v)))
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


def plan_of(robot: Robot) -> Optional[Plan]:
    """Return the robot's :class:`Plan` (a closed form, or a 7-DOF arm's free joint), or None."""
    try:
        return robot.__dict__['_ik_plan']
    except KeyError:
        pass
    route, name, ideal, plan, free = _route(robot), None, None, None, -1
    if route.closed_form is not None:
        name = route.closed_form
    elif route.free_joint is not None:
        free, name = route.free_joint
    elif route.near is not None:
        name, ideal = route.near
    if name is not None:
        code, pack = family(name).code, robot.kernel_pack
        compiled = None if free >= 0 else ik_plan(code, pack, robot.n, None if ideal is None else (
            ideal.axes.h, ideal.axes.r, end_pose(robot, np.zeros(robot.n))))
        plan = Plan(name, ClosedForm(code, pack, robot.lower, robot.upper, compiled), free,
                    robot.q_mid, 'analytic:' + name + ('' if ideal is None else '+polish'),
                    ideal)
    robot.__dict__['_ik_plan'] = plan
    # solve_ik's usual call reads these three in one lookup (a plain tuple: () for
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


def explain(robot: Robot) -> List[Tuple[str, Optional[str]]]:
    """Return (family, None if it applies else the first requirement the arm misses)."""
    return [(f.name, f.why_not(robot)) for f in FAMILIES]
