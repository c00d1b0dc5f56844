"""Batch IK: many targets in one call (a workspace sample, or a Cartesian path)."""

from dataclasses import dataclass

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from .numeric import check_positive
from .result import DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_POSITION_TOLERANCE
from .route import plan_of
from ..kernels import ik as _k
from ..robot import Robot
from ..transforms.validation import as_array, check_transform, ORTHONORMALITY_TOL


@dataclass
class BatchIKResult:
    """Per target: joints ``q`` (N, n), ``success`` (N,), and the residuals (N,) of ``q``.

    ``success[k]`` is True only when FK of ``q[k]`` meets both tolerances and ``q[k]`` is within
    the joint limits (checked after the solver, as for single calls).
    """

    q: np.ndarray
    success: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray


def solve_ik_batch(robot: Robot, T_0_targets: ArrayLike, seeds: Optional[ArrayLike] = None,
                   path: bool = False, position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
                   orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE,
                   position_only: bool = False, restarts: int = 50, max_iterations: int = 30,
                   seed: int = 0) -> BatchIKResult:
    """Solve IK for every target of ``T_0_targets`` (N, 4, 4) in one compiled call.

    A robot with a closed form (:mod:`.route`) gets, per target, its solution within the
    limits closest to the seed (or, with ``path``, to the previous answer); targets it has no
    such solution for (and robots without a closed form) go to the numerical solver.

    Parameters
    ----------
    seeds : array_like (N, n) or (n,), optional
        Start of each target (a single vector is used for all); default the middle of the
        limits. With ``path=True`` only the first seed is used.
    path : bool
        The targets are consecutive poses of one path: solve in order, each from the previous
        solution, so the joints follow one continuous branch. Otherwise targets are independent
        and solved in parallel.
    restarts : int
        Random restarts within the limits per target when the seed's attempt fails (there is
        no wall-clock limit inside a batch; this and ``max_iterations`` bound the work).
    seed : int
        Seed of the random restarts (results are reproducible).

    """
    plan = plan_of(robot)
    closed = plan is not None and plan.free_index < 0      # every target has a closed form
    T = T_0_targets
    # a float64 (N, 4, 4) batch for a closed form is checked by the compiled call itself,
    # target by target on its threads (check_transform then only words the error)
    in_kernel = closed and isinstance(T, np.ndarray) and T.dtype == np.float64 and \
        T.ndim == 3 and T.shape[1:] == (4, 4)
    if not in_kernel:
        T = check_transform(T, 'targets')
    if T.ndim != 3:
        raise ValueError(f'targets: expected shape (N, 4, 4), got {T.shape}')
    check_positive(position_tolerance=position_tolerance,
                   orientation_tolerance=orientation_tolerance)
    N = T.shape[0]
    lo, hi = robot.lower, robot.upper
    if seeds is None:
        Q0 = robot.q_middle[None, :]
    else:
        Q0 = robot.check_joint_vector(as_array(seeds, 'seeds', (robot.n,)), 'seeds')
        Q0 = Q0.reshape(-1, robot.n)
    # one seed for all is passed as one row; the numerical solver's rows are taken from it
    Q0 = np.ascontiguousarray(Q0 if len(Q0) == 1 else np.broadcast_to(Q0, (N, robot.n)),
                              dtype=float)
    T = np.ascontiguousarray(T)
    tol_p, tol_o = float(position_tolerance), float(orientation_tolerance)
    if closed:                           # every target's closed form, in one compiled call
        Q, ok, ep, eo, bad = _k.solutions_batch(plan.form, T, Q0, _k.Tolerances(
            tol_p, tol_o, bool(position_only), False, ORTHONORMALITY_TOL if in_kernel else 0.0),
            bool(path))
        if bad >= 0:
            check_transform(T, 'targets')          # raises, naming the first bad target
        rest = np.flatnonzero(~ok)
    else:
        Q, rest = None, np.arange(N)
    if len(rest):
        w = np.ones(6)
        w[3:] = 0.0 if position_only else 1.0
        Qn, epn, eon, okn = _k.lm_batch(
            np.ascontiguousarray(np.broadcast_to(Q0, (N, robot.n))[rest]), robot.kernel_pack,
            np.ascontiguousarray(T[rest]), _k.LMOptions(lo, hi, w, tol_p, tol_o,
                                                        bool(position_only),
                                                        int(max_iterations)),
            int(restarts), int(seed), bool(path) and not closed)
        if Q is None:
            Q, ok, ep, eo = Qn, okn, epn, eon
        else:
            Q[rest], ok[rest], ep[rest], eo[rest] = Qn, okn, epn, eon
    # success is the kernels' FK check of each answer (the same fk and tolerances as
    # pose_error), after the shift into the limits; never the solver's convergence alone
    return BatchIKResult(Q, ok, ep, eo)
