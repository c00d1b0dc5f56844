"""Joint solutions of a Cartesian path that stay on one continuous branch.

:func:`solve_ik_path` interpolates straight lines through the waypoints
(:func:`.interpolate.cartesian_steps`, MoveIt's steps) and solves every step:

- **closed form** (the arm's :class:`~dh_kinematics.ik.route.Plan`; a 7-DOF arm's free joint
  held at its start value): every step's solution set, and the sequence from ``q_start``
  through them that reaches the most steps with each joint step within its bound, the
  smallest sum of squared joint steps among those (``native/ik/path.hpp``). A branch the greedy
  choice (the solution nearest the previous one) would take into a joint limit or a dead end
  is not taken if another reaches further.
- **numerical** (also where a held free joint stops a 7-DOF arm's closed form): each step
  seeded by the previous answer.

With ``constraints`` (:mod:`dh_kinematics.ik.constraints`, MoveIt's path constraints), a
solution that does not meet them all is no solution: the closed forms' sets are filtered
before the choice, the numerical path stops at the first step whose answer fails them (as
MoveIt's IK, given the constraints as its validity callback, fails there).

Either way the path then ends before the first step that is not continuous: a joint step
above its bound, or a joint-space step whose midpoint's pose leaves the line by more than the
step itself (a branch change between two close poses moves the tool far off the line). With
``jump_threshold`` > 0, MoveIt's relative test follows (a step's summed joint distance above
``jump_threshold`` times the mean truncates the path, its fraction scaled as MoveIt scales it).
"""

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .interpolate import cartesian_steps
from ..ik.batch import solve_ik_batch
from ..ik.constraints import first_satisfying, meeting
from ..ik.numeric import check_positive
from ..ik.result import DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_POSITION_TOLERANCE
from ..ik.route import plan_of
from ..kernels import ik as _k
from ..kinematics import end_pose
from ..robot import Robot
from ..transforms.validation import check_transform

#: The largest step of a revolute joint between two interpolated poses that can be continuous
#: when no threshold is given (rad): a quarter turn.
DEFAULT_REVOLUTE_JUMP = np.pi / 2
#: The floors of the midpoint test: position (m) and rotation (rad).
MIDPOINT_FLOOR = (1e-3, 0.02)


@dataclass
class PathResult:
    """A Cartesian path's joint solution.

    ``q`` (K + 1, n): the start and the K steps solved (K <= the steps interpolated);
    ``T`` (S, 4, 4): every interpolated target, the start's pose excluded; ``fraction``: as
    MoveIt's ``computeCartesianPath`` returns it (waypoints fully reached, plus the part of the
    next, over the number of waypoints); ``waypoints_reached``: waypoints fully reached;
    ``break_step``: the index into ``T`` of the first step not solved continuously, or None;
    ``reason``: why it stopped there ('' when complete); ``solver``: ``'closed_form:<family>'``
    or ``'numeric'``.
    """

    q: np.ndarray
    T: np.ndarray
    fraction: float
    waypoints_reached: int
    break_step: Optional[int]
    reason: str
    solver: str

    @property
    def complete(self) -> bool:
        """True when every waypoint was reached."""
        return self.break_step is None


def _first_off_line(robot, Q, T_all):
    """Return the first step k whose joint-space midpoint leaves the line, or None.

    ``Q`` (K + 1, n) from the start, ``T_all`` (K + 1, 4, 4) the start's pose and the targets
    (``native/ik/path.hpp``, with the floors :data:`MIDPOINT_FLOOR`).
    """
    k = _k.first_off_line(robot.kernel_pack, np.ascontiguousarray(Q, dtype=float),
                          np.ascontiguousarray(T_all, dtype=float), *MIDPOINT_FLOOR)
    return k if k >= 0 else None


def _first_jump(Q, jump):
    """Return the first step k with a joint step above ``jump`` (n,), or None."""
    k = np.flatnonzero((np.abs(np.diff(Q, axis=0)) > jump).any(axis=1))
    return int(k[0]) if len(k) else None


def _relative_jump(Q, factor):
    """Return MoveIt's relative jump index into Q (K + 1, n) (a state count), or None."""
    if factor <= 0.0 or len(Q) < 2:
        return None
    dist = np.abs(np.diff(Q, axis=0)).sum(axis=1)
    k = np.flatnonzero(dist > factor * dist.mean())
    return int(k[0]) + 1 if len(k) else None


def _fraction(reached, steps):
    """Return MoveIt's fraction for ``reached`` steps solved of segments with ``steps`` each."""
    W = len(steps)
    if W == 0:
        return 0.0
    done = np.cumsum(steps)
    full = int(np.searchsorted(done, reached, side='right'))      # segments fully reached
    if full >= W:
        return 1.0
    partial = reached - (done[full - 1] if full else 0)
    return full / W + (partial / steps[full]) / W


def _jump_bounds(robot, revolute, prismatic):
    """Return the per-joint step bound (n,): the thresholds given, else the defaults."""
    rev = revolute if revolute > 0.0 else DEFAULT_REVOLUTE_JUMP
    pri = prismatic if prismatic > 0.0 else np.inf
    return np.where(robot.is_prismatic, pri, rev)


def _closed_form_path(robot, plan, T, q_start, lower, upper, tolerances, jump, constraints):
    """Return (the continuous closed-form steps (K, n) from q_start, why step K has none).

    native/ik/path.hpp: every step's solution set, those that fail a constraint removed, then
    the continuous path through them. ``why``: '' unless the constraints removed solutions of
    step K.
    """
    form = plan.form._replace(lo=lower, hi=upper)
    free = plan.free_index
    held = float(q_start[free]) if free >= 0 else 0.0
    if not constraints:
        return _k.closed_form_path(form, T, q_start, tolerances, free, held, jump), ''
    S, count = _k.path_solutions(form, T, q_start, tolerances, free, held)
    valid = np.arange(S.shape[1]) < count[:, None]
    keep = np.zeros_like(valid)
    keep[valid] = meeting(robot, S[valid], constraints).all(axis=1)
    # each set's kept solutions first, in their order
    order = np.argsort(~keep, axis=1, kind='stable')
    kept = np.ascontiguousarray(np.take_along_axis(S, order[:, :, None], axis=1))
    Q = _k.continuous_path(form, kept, keep.sum(axis=1), q_start, jump)
    k = len(Q)
    if k == len(T) or keep[k].sum() == count[k]:
        return Q, ''
    within = [True] * int(count[k])
    _, why = first_satisfying(robot, list(S[k, :count[k]]), within, constraints)
    return Q, why or f'{int(keep[k].sum())} of its {int(count[k])} solutions meet the ' \
        'constraints, none of them continuous with the previous step within the bounds'


def solve_ik_path(robot: Robot, waypoints: ArrayLike, q_start: ArrayLike, max_step: float = 0.01,
                  max_rotation_step: float = 0.0, jump_threshold: float = 0.0,
                  revolute_jump_threshold: float = 0.0, prismatic_jump_threshold: float = 0.0,
                  lower: Optional[ArrayLike] = None, upper: Optional[ArrayLike] = None,
                  position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
                  orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
                  constraints: Sequence = (), collision=None, rest=None) -> PathResult:
    """Solve the straight-line path from FK(q_start) through ``waypoints`` (end frame poses).

    Parameters
    ----------
    robot : Robot
    waypoints : array_like, shape (W, 4, 4) or (4, 4)
        T_base_end of each waypoint (the end frame, tool included), in the base frame.
    q_start : array_like, shape (n,)
        The start configuration; the path starts at its end pose.
    max_step : float
        The longest step in position (m), > 0 (MoveIt's ``max_step``).
    max_rotation_step : float
        The largest step in rotation (rad); 0: position alone sets the steps.
    jump_threshold : float
        MoveIt's relative jump factor (> 0 to use it; segments then take at least 10 steps).
    revolute_jump_threshold, prismatic_jump_threshold : float
        The largest joint step (rad, m) of a continuous path; 0: a quarter turn for revolute
        joints, none for prismatic ones.
    lower, upper : array_like, shape (n,), optional
        Joint bounds for the path (MoveIt's ``path_constraints`` joint constraints), within
        the robot's limits; default the limits.
    position_tolerance, orientation_tolerance : float
        The FK check of each step's solution (m, rad).
    constraints : sequence, optional
        :class:`~dh_kinematics.ik.constraints.PositionConstraint` and
        :class:`~dh_kinematics.ik.constraints.OrientationConstraint` every step's solution
        must meet (the start configuration need not).
    collision : CollisionScene, optional
        The path stops before the first step whose solution collides
        (:class:`~dh_kinematics.collision.CollisionScene`; the joints off the chain from the
        values vector ``rest``): the continuous path has no other solution there, as another
        branch is a jump.

    Returns
    -------
    PathResult

    """
    q_start = robot.check_joint_vector(np.asarray(q_start, dtype=float), 'q_start')
    if q_start.shape != (robot.n,):
        raise ValueError(f'q_start: expected shape ({robot.n},), got {q_start.shape}')
    W = check_transform(waypoints, 'waypoints')
    W = W.reshape(-1, 4, 4)
    for name, value in (('max_step', max_step), ('max_rotation_step', max_rotation_step),
                        ('jump_threshold', jump_threshold),
                        ('revolute_jump_threshold', revolute_jump_threshold),
                        ('prismatic_jump_threshold', prismatic_jump_threshold)):
        if not (np.isfinite(value) and value >= 0.0):
            raise ValueError(f'{name} = {value}: expected a finite value >= 0')
    if not max_step > 0.0:
        raise ValueError(f'max_step = {max_step}: expected > 0 (the longest step, m)')
    check_positive(position_tolerance=position_tolerance,
                   orientation_tolerance=orientation_tolerance)
    lo = robot.lower if lower is None else np.maximum(robot.lower, np.asarray(lower, float))
    hi = robot.upper if upper is None else np.minimum(robot.upper, np.asarray(upper, float))
    if lo.shape != (robot.n,) or hi.shape != (robot.n,) or (lo > hi).any():
        raise ValueError(f'lower, upper: expected {robot.n} bounds each, lower <= upper '
                         'within the joint limits')
    lo, hi = np.ascontiguousarray(lo, dtype=float), np.ascontiguousarray(hi, dtype=float)
    T_start = end_pose(robot, q_start)
    steps = cartesian_steps(T_start, W, float(max_step), float(max_rotation_step),
                            10 if jump_threshold > 0.0 else 1)
    T = np.ascontiguousarray(steps.T)
    jump = _jump_bounds(robot, float(revolute_jump_threshold), float(prismatic_jump_threshold))
    tol = _k.Tolerances(float(position_tolerance), float(orientation_tolerance), False, False,
                        0.0)
    T_all = np.concatenate([T_start[None], T])

    constraints = tuple(constraints)

    def continuous(Q, why):
        """Return (Q from the start, steps continuous, the cuts found, why the last has none)."""
        Q = np.concatenate([q_start[None], Q])
        cut = [k for k in (_first_jump(Q, jump), _first_off_line(robot, Q, T_all[:len(Q)]))
               if k is not None]
        return Q, min(cut) if cut else len(Q) - 1, cut, why

    plan = plan_of(robot)
    best = None
    if plan is not None:
        best = continuous(*_closed_form_path(robot, plan, T, q_start, lo, hi, tol, jump,
                                             constraints)) + ('closed_form:' + plan.family,)
    if best is None or (best[1] < len(T) and plan.free_index >= 0):
        # numerical, or where a 7-DOF arm's held free joint stops the closed form
        numeric = continuous(*_numeric_path(robot, T, q_start, lo, hi, position_tolerance,
                                            orientation_tolerance, constraints)) + ('numeric',)
        if best is None or numeric[1] > best[1]:
            best = numeric
    Q, reached, cut, why, solver = best
    if collision is not None:
        for k in range(1, reached + 1):
            hit = collision.in_collision(collision.values_for(Q[k], rest))
            if hit is not None:
                Q, reached, cut, why = Q[:k], k - 1, [], f'avoid_collisions ({hit})'
                break
    reason = '' if reached >= len(T) else _reason(reached, len(Q) - 1, cut, why)
    Q = Q[:reached + 1]
    fraction = _fraction(reached, steps.steps)
    rel = _relative_jump(Q, float(jump_threshold))
    if rel is not None:
        fraction *= rel / len(Q)
        Q, reached = Q[:rel], rel - 1
        reason = f'step {reached}: a joint-space jump (above {jump_threshold:g} x the mean step)'
    done = int(np.searchsorted(np.cumsum(steps.steps), reached, side='right'))
    return PathResult(Q, T, float(fraction), done, None if reached >= len(T) else reached,
                      reason, solver)


def _reason(reached, solved, cut, why=''):
    """Return why the path stopped at step ``reached`` (of the ``solved`` ones)."""
    if reached == solved:
        return f'step {reached}: ' + (
            why or 'no solution continuous with the previous step within the bounds')
    return f'step {reached}: the joints jump between steps {reached - 1} and {reached}' \
        if reached else 'step 0: the joints jump from the start'


#: Steps the numerical path solves per compiled call (it stops at a chunk with a failure).
NUMERIC_CHUNK = 128


def _numeric_path(robot, T, q_start, lo, hi, tol_p, tol_o, constraints=()):
    """Return (steps (K, n), why step K's answer is none: '' unless it fails the constraints).

    The steps are solved in order, each seeded by the previous, until one fails. One attempt
    per step, no random restart (a restart lands anywhere: a jump), as MoveIt's
    computeCartesianPath asks its IK.
    """
    out, seed = [], q_start
    for a in range(0, len(T), NUMERIC_CHUNK):
        r = solve_ik_batch(robot, T[a:a + NUMERIC_CHUNK], seeds=seed[None], path=True,
                           position_tolerance=tol_p, orientation_tolerance=tol_o, restarts=0,
                           max_iterations=100)
        solved = r.success & (r.q >= lo).all(axis=1) & (r.q <= hi).all(axis=1)
        ok = solved.copy()
        if constraints and ok.any():
            ok[ok] = meeting(robot, r.q[ok], constraints).all(axis=1)
        bad = np.flatnonzero(~ok)
        out.append(r.q[:bad[0] if len(bad) else len(r.q)])
        if len(bad):
            if solved[bad[0]]:                  # solved within the bounds: the constraints
                _, why = first_satisfying(robot, [r.q[bad[0]]], [True], constraints)
                return np.concatenate(out), why
            break
        seed = r.q[-1]
    return (np.concatenate(out) if out else np.zeros((0, robot.n))), ''
