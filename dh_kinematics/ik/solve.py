"""One IK entry point: the closed form where the structure allows, else the numerical solver."""

import math
import time

from typing import List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .numeric import _score, check_positive, seed_vector, solve_ik_numeric
from .pose_error import pose_error
from .result import (DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_POSITION_TOLERANCE,
                     DEFAULT_TIMEOUT, IKResult, Prefer)
from .route import plan_of
from ..kernels import ik as _k
from ..kinematics import end_pose
from ..robot import Robot
from ..transforms.validation import check_transform, ORTHONORMALITY_TOL


def warm_up(robot: Robot) -> None:
    """Run every path of single-target IK once, so that no request is the first.

    The kernels are compiled at install time; what a first call still pays is Python's own
    first pass (enum members, caches) and the CPU caches, well under a millisecond.
    """
    q = robot.q_home
    T = end_pose(robot, q)
    for prefer in Prefer:
        solve_ik(robot, T, seed=q, timeout=0.01, prefer=prefer)
        solve_ik_numeric(robot, T, seed=q, timeout=0.01, prefer=prefer)
    pose_error(T, T)


def warm_up_closed_form(robot: Robot) -> None:
    """Run :func:`solve_closed_form` once on every path (for the node's own use)."""
    q = robot.q_home
    T = end_pose(robot, q)
    for prefer in Prefer:
        solve_closed_form(robot, T, seed=q, prefer=prefer)


def _positive(v):
    """Return True when v is a positive finite float (the common case, checked fast)."""
    return type(v) is float and 0.0 < v < _INF


#: The plan fields solve_closed_form reads where a robot has no plan (no free joint either).
_NO_PLAN = (None, None, -1, None, None, None)
_INF, _FAR, _MANIPULABILITY = math.inf, Prefer.FARTHEST_FROM_LIMITS, Prefer.MANIPULABILITY
_TOL_P, _TOL_O = DEFAULT_POSITION_TOLERANCE, DEFAULT_ORIENTATION_TOLERANCE
_CLOSEST = Prefer.CLOSEST_TO_SEED
_DEFAULT_TOLERANCES = (_TOL_P, _TOL_O, False, False, ORTHONORMALITY_TOL)


def solve_closed_form(robot: Robot, T_0_target: ArrayLike, seed: Optional[ArrayLike] = None,
                      position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
                      orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
                      position_only: bool = False,
                      prefer: Prefer = Prefer.CLOSEST_TO_SEED,
                      free_value: Optional[float] = None) -> Optional[IKResult]:
    """Solve by the robot's closed form alone; None when it has none or it finds nothing.

    Takes microseconds and no timeout: the part of :func:`solve_ik` that a caller can run
    where a numerical search must not (the node's own process). Arguments as there.
    ``free_value``: for a 7-DOF arm with a free joint (:func:`.route.free_joint_structure`,
    e.g. the iiwa's joint 3), the value it is held at; every solution with that value.

    One compiled call (``_native.solve``) checks the target and the seed, solves, checks every
    solution with FK, shifts and orders them; only when it refuses an argument are the checks
    with their messages run here.
    """
    plan, free_index, v = plan_of(robot), -1, 0.0
    _, form, free, q_mid, solver, _ = plan or _NO_PLAN
    if free_value is None:
        if plan is None or free >= 0:            # none, or the free joint's value is needed
            return None
    else:
        if free < 0:
            raise ValueError(f'free_value: {robot.name} has no free joint (only a 7-DOF arm '
                             'whose other joints decompose with one held has one)')
        free_index, v = free, float(free_value)
        if not (math.isfinite(v) and robot.lower[free_index] <= v <= robot.upper[free_index]):
            name = robot.joints[free_index].name
            raise ValueError(f'free_value: {v} is outside the limits of {name} '
                             f'[{robot.lower[free_index]:g}, {robot.upper[free_index]:g}]')
    if position_tolerance is _TOL_P and orientation_tolerance is _TOL_O and \
            position_only is False and prefer is _CLOSEST:
        tolerances = _DEFAULT_TOLERANCES           # the usual call: nothing to check or build
    else:
        if not ((position_tolerance is _TOL_P or _positive(position_tolerance)) and
                (orientation_tolerance is _TOL_O or _positive(orientation_tolerance))):
            check_positive(position_tolerance=position_tolerance,
                           orientation_tolerance=orientation_tolerance)
        # kernels.ik.Tolerances' fields as a plain tuple (a NamedTuple costs more)
        tolerances = (position_tolerance, orientation_tolerance, position_only, prefer is _FAR,
                      ORTHONORMALITY_TOL)
    res = _k.solve(form, T_0_target, q_mid if seed is None else seed, tolerances, free_index, v,
                   solver)
    if res is False:                     # refused: check here, with the field named
        T_0_target = np.ascontiguousarray(check_transform(T_0_target, 'target'))
        seed = np.ascontiguousarray(seed_vector(robot, seed))
        res = _k.solve(form, T_0_target, seed, _k.Tolerances(
            float(position_tolerance), float(orientation_tolerance), bool(position_only),
            prefer is _FAR, ORTHONORMALITY_TOL), free_index, v, solver)
        if res is False:
            raise ValueError(f'target: not a homogeneous transform: {T_0_target.tolist()}')
    if res is None or prefer is not _MANIPULABILITY:
        return res
    seed_v = seed_vector(robot, seed)
    Q, flags = res.solution_array, res.within_limits
    order = np.argsort([_score(robot, q, seed_v, prefer) for q in Q], kind='stable')
    Q, flags = Q[order], [flags[j] for j in order]
    i = flags.index(True) if True in flags else 0
    ep, eo = _k.end_error(Q[i], form.packed, np.ascontiguousarray(T_0_target, float))
    return IKResult(res.status, Q[i].copy(), ep, eo, res.message, Q, flags, 0, solver)


#: Finest step of the free-joint search of :func:`solve_ik` (radians, or metres).
FREE_STEP = 0.05


_offsets = {}


def _free_offsets(span):
    """Return the free joint's offsets from the seed's value to try, up to +-span (cached).

    Coarse to fine: steps of 0.8 rad halving down to FREE_STEP, each pass nearest the seed's
    value first and only offsets not tried before.
    """
    key = round(span, 9)
    if key not in _offsets:
        if len(_offsets) > 64:
            _offsets.clear()
        out, step, first = [], 0.8, True
        while step >= FREE_STEP * 0.99:
            for k in range(1, int(span / step) + 1):
                if first or k % 2:                    # new at this level
                    out += [k * step, -k * step]
            step, first = step / 2, False
        _offsets[key] = np.array(out)
    return _offsets[key]


def _search_free_joint(robot, T, seed, plan, deadline, args):
    """Return the solve at the first value of the free joint (from the seed's out) with an answer.

    The seed's value first; the others in one compiled loop (``free_search``), then the value
    it found is solved. ``plan``: the arm's free-joint :class:`.route.Plan`.
    """
    k = plan.free_index
    lo, hi = robot.lower[k], robot.upper[k]
    v0 = min(max(seed[k], lo), hi)
    res = solve_closed_form(robot, T, seed, *args, free_value=v0)   # mostly enough
    if res is not None and res.success:
        return res
    values = v0 + _free_offsets(hi - lo)
    values = values[(values >= lo) & (values <= hi)]
    tol_p, tol_o, position_only, _ = args
    i = _k.free_search(plan.form, np.ascontiguousarray(T), seed,
                       _k.Tolerances(float(tol_p), float(tol_o), bool(position_only), False,
                                     0.0), k, values, max(0.0, deadline - time.perf_counter()))
    if i < 0:
        return None
    res = solve_closed_form(robot, T, seed, *args, free_value=float(values[i]))
    return res if res is not None and res.success else None


def _seeded_free_answer(robot, T, seed):
    """Return a free-joint arm's answer with that joint at the seed's value, if it has one.

    The first value :func:`_search_free_joint` tries, in one compiled call (the usual
    request: default tolerances and order); None for any other arm or seed, or no answer.
    """
    call = robot.__dict__.get('_ik_free_call')
    if call is None:
        plan_of(robot)
        call = robot.__dict__.get('_ik_free_call', ())
    if not call:
        return None
    form, q_mid, solver, k, lo, hi = call
    s = q_mid if seed is None else seed
    if type(s) is not np.ndarray or s.shape != q_mid.shape:
        return None
    v = min(max(float(s[k]), lo), hi)
    if v != v:                                                   # NaN: checked on the way
        return None
    res = _k.solve(form, T, s, _DEFAULT_TOLERANCES, k, v, solver)
    return res if res is not False and res is not None and res.success else None


def solve_ik(robot: Robot, T_0_target: ArrayLike, seed: Optional[ArrayLike] = None,
             timeout: float = DEFAULT_TIMEOUT,
             position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
             orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
             position_only: bool = False, prefer: Prefer = Prefer.CLOSEST_TO_SEED,
             rng: Optional[np.random.Generator] = None,
             free_value: Optional[float] = None, collision=None,
             rest: Optional[ArrayLike] = None, all_free: bool = False) -> IKResult:
    """Solve IK for the end frame; every analytic solution where the structure allows.

    With a closed form (:mod:`.route`) all of its solutions are returned in
    ``result.solutions`` (each checked with FK against the tolerances; revolute joints shifted
    by 2 pi into the limits, nearest the seed), ordered by ``prefer``, with ``within_limits``
    flags; the answer ``q`` is the first one within the limits. Status JOINT_LIMITS when
    solutions exist but none is within the limits. Without a closed form, or when it finds
    nothing (a numerical edge), :func:`.numeric.solve_ik_numeric` runs with the remaining
    time. Arguments as there.

    A 7-DOF arm with a free joint (:func:`.route.free_joint_structure`): with
    ``free_value`` every solution with the free joint held there (:func:`solve_closed_form`);
    without, the free joint is searched from the seed's value outwards, coarse to fine
    (down to :data:`FREE_STEP`, within its limits, until the timeout), and the first value
    with a solution within the limits gives the answer and its solutions.

    ``collision``: a :class:`~dh_kinematics.collision.CollisionScene`; the answer is then the
    preferred collision-free solution (:mod:`.avoid`), status COLLISION when every one found
    collides. ``rest``: the scene's values vector for the joints off the chain (a gripper's).
    ``solutions`` then holds the answer alone (the solutions are checked in order until one is
    free), or with ``all_free`` every collision-free one.
    """
    if not (type(timeout) is float and 0.0 < timeout < _INF):
        check_positive(timeout=timeout)
    usual = free_value is None and collision is None and position_tolerance is _TOL_P and \
        orientation_tolerance is _TOL_O and position_only is False and prefer is _CLOSEST
    if usual:
        # the usual call (a closed form, the default tolerances and order): one compiled call
        # that checks its arguments itself (False: one to check here, with its message)
        call = robot.__dict__.get('_ik_call')           # (): no closed form without a held joint
        if call:
            res = _k.solve(call[0], T_0_target, call[1] if seed is None else seed,
                           _DEFAULT_TOLERANCES, -1, 0.0, call[2])
            if res:
                return res
    t0 = time.perf_counter()          # (the compiled call above takes microseconds)
    if collision is not None:
        from .avoid import solve_ik_avoiding
        kw = {} if free_value is None else {'free_value': free_value}
        return solve_ik_avoiding(robot, T_0_target, collision, rest, seed, timeout, rng,
                                 all_free, position_tolerance=position_tolerance,
                                 orientation_tolerance=orientation_tolerance,
                                 position_only=position_only, prefer=prefer, **kw)
    if usual and robot.__dict__.get('_ik_free_call') != ():    # (): a plan without a free joint
        res = _seeded_free_answer(robot, T_0_target, seed)
        if res is not None:
            return res
    res = solve_closed_form(robot, T_0_target, seed, position_tolerance, orientation_tolerance,
                            position_only, prefer, free_value)
    if res is not None:
        return res
    plan = plan_of(robot) if free_value is None else None
    if plan is not None and plan.free_index >= 0:
        res = _search_free_joint(robot, T_0_target, seed_vector(robot, seed), plan,
                                 t0 + timeout, (position_tolerance, orientation_tolerance,
                                                position_only, prefer))
        if res is not None:
            return res
    remaining = max(timeout - (time.perf_counter() - t0), 1e-6)
    return solve_ik_numeric(robot, T_0_target, seed=seed, timeout=remaining,
                            position_tolerance=position_tolerance,
                            orientation_tolerance=orientation_tolerance,
                            position_only=position_only, prefer=prefer, rng=rng)


def solve_analytic(robot: Robot, T_0_end: np.ndarray,
                   seed: Optional[np.ndarray] = None) -> Tuple[Optional[str], List[np.ndarray]]:
    """Return (structure name, list of joint vectors) reaching T_0_end, or (None, []).

    ``T_0_end`` is the end frame (tool, or frame n) in frame 0. Revolute joints are in
    (-pi, pi]. The list may contain near duplicates at singular configurations and answers
    outside the joint limits; :func:`solve_ik` shifts them into the limits and checks each
    with FK. ``seed`` fixes the free angle at a wrist singularity.
    """
    plan = plan_of(robot)
    if plan is None or plan.free_index >= 0:
        return None, []
    seed = np.zeros(robot.n) if seed is None else np.asarray(seed, dtype=float)
    Q = _k.candidates(*plan.form[:2], np.ascontiguousarray(T_0_end, dtype=float), seed)
    return plan.family, list(Q)
