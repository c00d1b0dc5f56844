"""The IK area of the native extension (``native/bind/bind_ik.cpp``).

The numerical solver (``native/ik_numeric.hpp``: damped least squares, the pose error, the
shift into the limits) and the closed forms (``native/ik_analytic.hpp``,
``native/ik_geometric.hpp``). :data:`FAMILIES` is the closed forms' table as the extension
exports it, one row per family: (name, code, joints the kernel reads);
:mod:`dh_kinematics.ik.families` gives each name its recognizer, :mod:`dh_kinematics.ik.route`
chooses a robot's plan, and :mod:`dh_kinematics.ik.solve` / :mod:`dh_kinematics.ik.batch`
call the entry points below with it.

Candidates are joint values q (not DH angles): q_i = theta_i - theta offset_i for a revolute
joint and q_i = d_i - d offset_i for a prismatic one. ``candidates(code, packed, T_0_end,
seed)`` returns the raw joint vectors (k, n), revolute values wrapped into [-pi, pi), not yet
checked. ``solutions(code, packed, T_0_end, seed, lo, hi, tol_p, tol_o, position_only,
farthest_from_limits)`` returns every distinct solution meeting the tolerances, shifted by
2 pi into the limits nearest the seed and checked with FK, best first: (Q (k, n), |e_p| (k,),
|e_o| (k,), within limits (k,)). Both raise ValueError for an unknown code or a model with
another number of joints.
"""

from .._native import (candidates, end_error, FAMILIES, free_search, IKResultBase, LAMBDA_0,
                       lm_batch, lm_solve, MAX_SOLUTIONS, pose_error_batch, set_ik_result,
                       solution_score, solutions, solutions_batch, solve, trig_atan2,
                       trig_sincos, wrap_into_limits)

#: A family's code by its name (the table's first two columns).
CODE = {name: code for name, code, _ in FAMILIES}

__all__ = ['CODE', 'FAMILIES', 'IKResultBase', 'LAMBDA_0', 'MAX_SOLUTIONS', 'candidates',
           'end_error', 'free_search', 'lm_batch', 'lm_solve', 'pose_error_batch',
           'set_ik_result', 'solution_score', 'solutions', 'solutions_batch', 'solve',
           'trig_atan2', 'trig_sincos', 'wrap_into_limits']
