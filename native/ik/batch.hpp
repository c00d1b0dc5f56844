// Four targets at once: the batch's best_solutions and the path sets run the axis-form
// families written once for one target and four (ik/family/: three_parallel, the planar
// arms, wrist_2_3_parallel, wrist_1_2_intersecting and the two read from the end) with each
// target in a lane of trig::V4: every lane runs the one-target operations in their order (the
// same IEEE operations, no FMA: -ffp-contract=off), so its candidates are the single call's
// bit for bit (test_ik_batch.py's four-target test checks it).
#pragma once

#include "ik/analytic.hpp"

namespace dhk {
namespace lanes4 {

using trig::V4;

// Whether best_solutions serves the kernel: a family written for lanes, with its plan.
inline bool in_lanes(Kernel kernel) {
  return kernel.plan && family_kernel(kernel.family).four;
}

// candidates() of four targets, for the kernels in_lanes: into Q[t] (MAX_SOLUTIONS, n) their
// k[t] raw joint vectors, four at a time (geometric_candidates', bit for bit).
inline void candidates(Kernel kernel, const Model& M, const double* const T_0_end[4],
                       const double* const seed[4], double* const Q[4], long* k) {
  const IkPlan& P = *kernel.plan;
  const FamilyRow& F = family_kernel(P.family);
  if (!F.reversed) {
    F.four(P.C, P.C, false, T_0_end, seed, Q, k);
  } else {                                  // G^-1 on the chain read from the end
    long n = P.C.n;
    double sr[4][MAX_AXES];
    const double* sp[4] = {sr[0], sr[1], sr[2], sr[3]};
    for (int t = 0; t < 4; ++t) joints_from_the_end(seed[t], n, sr[t]);
    F.four(P.R, P.C, true, T_0_end, sp, Q, k);
    for (int t = 0; t < 4; ++t) reverse_rows(Q[t], k[t], n);
  }
  for (int t = 0; t < 4; ++t) plan_rows_done(&P, M, T_0_end[t], Q[t], k[t]);
}

// best_solution of four targets, for the families in_lanes: their candidates four at a time,
// the rest of each as best_solution's (the same answers, bit for bit). ok[t], q_out (4, n),
// ep[t], eo[t].
inline void best_solutions(Kernel kernel, const Model& M, const double* const T_0_end[4],
                           const double* const seed[4], const double* lo, const double* hi,
                           double tol_p, double tol_o, bool position_only, bool* ok,
                           double* const q_out[4], double* ep, double* eo) {
  double Q[4][MAX_SOLUTIONS * MAX_AXES];
  double* const rows[4] = {Q[0], Q[1], Q[2], Q[3]};
  long k[4];
  candidates(kernel, M, T_0_end, seed, rows, k);
  for (int t = 0; t < 4; ++t)
    ok[t] = best_of_candidates(Q[t], k[t], M, T_0_end[t], seed[t], lo, hi, tol_p, tol_o,
                               position_only, q_out[t], ep[t], eo[t]);
}

}  // namespace lanes4
}  // namespace dhk
