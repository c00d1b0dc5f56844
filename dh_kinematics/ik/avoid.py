"""IK that avoids collisions: every branch of a closed form filtered, a search re-seeded.

The answer is the preferred solution (the order of :func:`.solve.solve_ik`) whose joint
vector the :class:`~dh_kinematics.collision.CollisionScene` finds collision-free:

* a closed form: all of its solutions are checked in order, nearest the seed first;
* a 7-DOF arm with a free joint: the free joint's values are searched from the seed's out
  until one has a collision-free solution;
* the numerical solver: re-seeded from random in-limit configurations until an answer is
  collision-free;

all within the timeout. When every solution found collides, the status is COLLISION (the ROS
layer answers NO_IK_SOLUTION, as move_group does) and the message names a colliding pair.
"""

import time

import numpy as np

from .result import IKResult, IKStatus

#: Most numerical re-seeds per request (each one a full solve within the remaining time).
MAX_RESEEDS = 1000


def _collision_free(robot, res, scene, rest, every=False):
    """Return (collision-free in-limit solutions, how many were checked, the first hit).

    In ``res``'s order; the check stops at the first free one unless ``every``.
    """
    if res is None:
        return [], 0, None
    sols = res.solutions if res.solutions else ([res.q] if res.success else [])
    flags = res.within_limits if res.solutions and res.within_limits is not None else \
        [True] * len(sols)
    free, checked, why = [], 0, None
    for q, ok in zip(sols, flags):
        if not ok:
            continue
        checked += 1
        hit = scene.in_collision(scene.values_for(q, rest))
        if hit is None:
            free.append(q)
            if not every:
                break
        elif why is None:
            why = hit
    return free, checked, why


def _answer(robot, T, res, free, tried, why):
    """Return the IKResult of the collision-free solutions ``free`` of ``tried`` checked."""
    from .pose_error import pose_error
    from ..kinematics import end_pose
    solver = f'{res.solver}+collision'
    if free:
        Q = np.array(free, dtype=float).reshape(len(free), robot.n)
        _, ep, eo = pose_error(end_pose(robot, Q[0]), T)
        return IKResult(IKStatus.SUCCESS, Q[0].copy(), float(ep), float(eo),
                        f'{tried - len(free)} solution(s) checked before it collide' if
                        tried > len(free) else '', Q, [True] * len(free), res.iterations,
                        solver)
    if tried:
        return IKResult(IKStatus.COLLISION, res.q, res.position_error, res.orientation_error,
                        f'every solution collides ({tried} found); one: {why}',
                        res.solution_array, res.within_limits, res.iterations, solver)
    return res


def filtered(robot, T, res, scene, rest=None, every=False) -> IKResult:
    """Return the IKResult ``res`` with its colliding solutions left out (COLLISION if all).

    ``solutions``: the first collision-free one in ``res``'s order; ``every``: all of them.
    """
    free, tried, why = _collision_free(robot, res, scene, rest, every)
    return _answer(robot, T, res, free, tried, why)


def solve_ik_avoiding(robot, T, scene, rest=None, seed=None, timeout=0.05, rng=None,
                      every=False, **kwargs) -> IKResult:
    """Return :func:`.solve.solve_ik`'s answer among the collision-free solutions only.

    ``scene``: a :class:`~dh_kinematics.collision.CollisionScene` of the robot; ``rest``: the
    tree's values vector the joints off the chain are taken from (None: home); ``every``:
    ``solutions`` lists every collision-free one (else the answer alone, checked in order
    until one is free). Other arguments as :func:`.solve.solve_ik`.
    """
    from .numeric import solve_ik_numeric
    from .route import plan_of
    from .solve import _free_offsets, solve_closed_form, solve_ik
    deadline = time.perf_counter() + timeout
    res = solve_ik(robot, T, seed=seed, timeout=timeout, rng=rng, **kwargs)
    free, tried, why = _collision_free(robot, res, scene, rest, every)
    if free or not tried:
        return _answer(robot, T, res, free, tried, why)
    plan = plan_of(robot)
    options = {k: v for k, v in kwargs.items() if k != 'free_value'}

    def more(other):
        nonlocal tried, why
        found, n, w = _collision_free(robot, other, scene, rest, every)
        tried, why = tried + n, why or w
        return _answer(robot, T, other, found, tried, why) if found else None
    if plan is not None and plan.free_index >= 0 and 'free_value' not in kwargs:
        k = plan.free_index
        lo, hi = robot.lower[k], robot.upper[k]
        v0 = float(np.clip(res.q[k], lo, hi))
        for v in v0 + _free_offsets(hi - lo):
            if time.perf_counter() > deadline:
                break
            if lo <= v <= hi:
                answer = more(solve_closed_form(robot, T, seed, free_value=float(v), **options))
                if answer is not None:
                    return answer
    elif plan is None:
        rng = np.random.default_rng(0) if rng is None else rng
        for _ in range(MAX_RESEEDS):
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                break
            other = solve_ik_numeric(robot, T, seed=rng.uniform(robot.lower, robot.upper),
                                     timeout=remaining, rng=rng, **options)
            answer = more(other) if other.success else None
            if answer is not None:
                return answer
    return _answer(robot, T, res, [], tried, why)
