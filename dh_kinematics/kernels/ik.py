"""The IK area of the native extension (``native/bind/bind_ik*.cpp``).

The numerical solver (``native/ik/numeric.hpp``: damped least squares, the pose error, the
shift into the limits) and the closed forms (``native/ik/analytic.hpp``,
``native/ik/family/``). :data:`FAMILIES` is the closed forms' table as the extension
exports it, one row per family: (name, code, joints the kernel reads, their kinds, the
conditions on the axes, whether it takes arms near them); :mod:`dh_kinematics.ik.families`
makes each row's recognizer, :mod:`dh_kinematics.ik.route`
chooses a robot's plan, and :mod:`dh_kinematics.ik.solve` / :mod:`dh_kinematics.ik.batch`
call the entry points below with it.

Candidates are the robot's joint values q (the joints' motion from q = 0, where the kernels
read the axes). ``candidates(code, packed, T_0_end, seed)`` returns the raw joint vectors (k,
n) of the model's own axes, revolute values wrapped into [-pi, pi), not yet checked.
``solutions(form, T_0_end, seed, tolerances)`` returns every distinct solution meeting the
tolerances, shifted by 2 pi into the limits nearest the seed and checked with FK, best first:
(Q (k, n), |e_p| (k,), |e_o| (k,), within limits (k,)). Both raise ValueError for an unknown
code or a model with another number of joints; each function's own docstring gives its
arguments.

The entry points take their constant arguments as options objects, the NamedTuples below
(any tuple of their fields in order will do: the hot path passes plain tuples):
:class:`ClosedForm` (a robot's plan has one), :class:`Tolerances` and :class:`LMOptions`.
"""

from typing import NamedTuple

import numpy as np

from .._native import (candidates, closed_form_path, continuous_path, end_error, FAMILIES,
                       first_off_line, free_search, ik_plan, IKResultBase, LAMBDA_0, lm_batch,
                       lm_solve,
                       MAX_SOLUTIONS, path_solutions, pose_error_batch, set_ik_result,
                       shift_into_limits, solution_score, solutions, solutions_batch, solve,
                       trig_atan2, trig_sincos)

#: A family's code by its name (the table's first two columns).
CODE = {row[0]: row[1] for row in FAMILIES}


class ClosedForm(NamedTuple):
    """A robot's closed form as the kernels take it.

    The family code, the robot's pack, the joint limits and the family's compiled plan
    (:func:`ik_plan`: the arm the kernel solves, prepared once; None for a held joint, whose
    chain is made per call). ``ik_plan(kind, packed, n, None)`` prepares the model's own axes;
    ``ik_plan(kind, packed, n, (h, r, E))`` an ideal arm's (axes h (n, 3) through r (n, 3),
    end frame E at q = 0) whose candidates are polished on the model's chain by Newton's
    method (``native/ik/polish.hpp``).
    """

    kind: int
    packed: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    plan: object = None


class Tolerances(NamedTuple):
    """Which closed-form solutions count and their order.

    |e_p| <= tol_p and (unless position_only) |e_o| <= tol_o; ordered by the margin to the
    limits with farthest_from_limits, else by distance to the seed (the batch and the
    free-joint search take the closest); with check_tol > 0 each target is checked as a
    transform within it by the kernel itself.
    """

    tol_p: float
    tol_o: float
    position_only: bool
    farthest_from_limits: bool
    check_tol: float


class LMOptions(NamedTuple):
    """The numerical solver's options: limits, pose-error weights (6,), tolerances, iterations."""

    lo: np.ndarray
    hi: np.ndarray
    w: np.ndarray
    tol_p: float
    tol_o: float
    position_only: bool
    max_iterations: int


__all__ = ['CODE', 'ClosedForm', 'FAMILIES', 'IKResultBase', 'LAMBDA_0', 'LMOptions',
           'MAX_SOLUTIONS', 'Tolerances', 'candidates', 'closed_form_path',
           'continuous_path', 'end_error', 'first_off_line', 'free_search', 'ik_plan', 'lm_batch',
           'lm_solve', 'path_solutions', 'pose_error_batch', 'set_ik_result',
           'shift_into_limits', 'solution_score', 'solutions', 'solutions_batch', 'solve',
           'trig_atan2', 'trig_sincos']
