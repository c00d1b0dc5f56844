"""Family codes of the compiled closed forms, and their two entry points.

The kernels are C++ in the native extension (``native/ik_analytic.hpp``); the derivations are
in :mod:`.analytic`, which recognises the structures (the registry with names and recognizers
is :data:`.analytic.FAMILIES`) and calls :func:`candidates`; :mod:`.solve` calls
:func:`solutions`. Candidates are joint values q (not DH angles): q_i = theta_i - theta
offset_i for a revolute joint and q_i = d_i - d offset_i for a prismatic one.

``candidates(code, packed, T_0_end, seed)`` returns the raw joint vectors (k, n), revolute
values wrapped into [-pi, pi), not yet checked. ``solutions(code, packed, T_0_end, seed, lo,
hi, tol_p, tol_o, position_only, farthest_from_limits)`` returns every distinct solution
meeting the tolerances, shifted by 2 pi into the limits nearest the seed and checked with FK,
best first: (Q (k, n), |e_p| (k,), |e_o| (k,), within limits (k,)). Both raise ValueError for
an unknown code or a model with another number of joints.
"""

from .._native import (BASE_WRIST_4_5_PARALLEL, BASE_WRIST_5_6_INTERSECTING, candidates,
                       CARTESIAN, CODES, CYLINDRICAL, free_search, MAX_SOLUTIONS, PLANAR_2R,
                       PLANAR_3R, RRP_SPHERICAL_WRIST, SCARA, solutions, SPHERICAL_WRIST,
                       THREE_PARALLEL, UR, WRIST_1_2_INTERSECTING, WRIST_2_3_PARALLEL,
                       WRIST_GENERAL)

__all__ = ['BASE_WRIST_4_5_PARALLEL', 'BASE_WRIST_5_6_INTERSECTING', 'CARTESIAN', 'CODES',
           'CYLINDRICAL', 'MAX_SOLUTIONS', 'PLANAR_2R', 'PLANAR_3R', 'RRP_SPHERICAL_WRIST',
           'SCARA', 'SPHERICAL_WRIST', 'THREE_PARALLEL', 'UR', 'WRIST_1_2_INTERSECTING',
           'WRIST_2_3_PARALLEL', 'WRIST_GENERAL', 'candidates', 'free_search', 'solutions']
