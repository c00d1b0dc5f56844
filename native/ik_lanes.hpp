// Four targets at once: the batch's best_solutions runs the closed-form kernels written once
// for one target and four (spherical_wrist_kernel in ik/spherical_wrist.hpp, the axis-form
// three_parallel_lanes in ik/family/three_parallel.hpp)
// with each target in a lane of trig::V4: every lane runs the one-target operations in their
// order (the same IEEE operations, no FMA: -ffp-contract=off), so its candidates are the
// single call's bit for bit (test_ik_batch.py's four-target test checks it).
#pragma once

#include "ik_analytic.hpp"

namespace dhk {
namespace lanes4 {

using trig::V4;

// spherical_wrist_kernel (ik_analytic.hpp) of four targets, with the instructions the CPU has.
DHK_CLONES inline void spherical_wrist(const Model& M, const double* const T[4],
                                       const double* theta1_free, const double* theta4_free,
                                       Table* Th, long* k) {
  spherical_wrist_kernel<V4>(M, T, theta1_free, theta4_free, Th, k);
}

// The four-target kernel of an axis-form family written for lanes (on the plan's chain, or
// on the chain read from the end for the families so recognized: `reversed`), or none.
using FourTargets = void (*)(const Chain&, const MotionOf<V4>&, const double* const[4],
                             double* const[4], long*);
inline FourTargets four_targets(long family, bool& reversed) {
  reversed = family == BASE_WRIST_4_5_PARALLEL;
  switch (family) {
    case THREE_PARALLEL: return three_parallel_four;
    case PLANAR_2R: case PLANAR_3R: return planar_four;
    case WRIST_2_3_PARALLEL: case BASE_WRIST_4_5_PARALLEL: return wrist_2_3_parallel_four;
    default: return nullptr;
  }
}

// Whether best_solutions serves the kernel on M: an axis-form family written for lanes with
// its plan, and spherical_wrist from a 6-joint table (own or rebuilt).
inline bool in_lanes(Kernel kernel, const Model& M) {
  bool reversed;
  if (kernel.source == AXES) return kernel.plan && four_targets(kernel.family, reversed);
  bool rebuilt = kernel.source == REBUILT_TABLE && M.canon;
  return M.n == 6 && (kernel.source == OWN_TABLE || rebuilt) &&
         kernel.family == SPHERICAL_WRIST;
}

// The plan's candidates of four targets (geometric_candidates' four at a time).
inline void plan_candidates(const IkPlan& P, const Model& M, const double* const T_0_end[4],
                            const double* const seed[4], double* const Q[4], long* k) {
  bool reversed;
  FourTargets K = four_targets(P.family, reversed);
  MotionOf<V4> G = motion_of_lanes<V4>(P.C, T_0_end);
  if (!reversed) {
    K(P.C, G, seed, Q, k);
  } else {                                  // G^-1 on the chain read from the end
    long n = P.C.n;
    double sr[4][MAX_AXES];
    const double* sp[4] = {sr[0], sr[1], sr[2], sr[3]};
    for (int t = 0; t < 4; ++t)
      for (long i = 0; i < n; ++i) sr[t][i] = -seed[t][n - 1 - i];
    K(P.R, reversed_motion(G), sp, Q, k);
    for (int t = 0; t < 4; ++t) reverse_rows(Q[t], k[t], n);
  }
  for (int t = 0; t < 4; ++t) plan_rows_done(&P, M, T_0_end[t], Q[t], k[t]);
}

// candidates() of four targets, for the families in_lanes: into Q[t] (MAX_SOLUTIONS, n) their
// k[t] raw joint vectors, four at a time (the single call's, bit for bit).
inline void candidates(Kernel kernel, const Model& M, const double* const T_0_end[4],
                       const double* const seed[4], double* const Q[4], long* k) {
  long n = M.n;
  if (kernel.source == AXES) return plan_candidates(*kernel.plan, M, T_0_end, seed, Q, k);
  bool rebuilt = kernel.source == REBUILT_TABLE;
  const Model& K = rebuilt ? canonical_model(M) : M;
  Flange F(K, true);
  double E[4][16], seed_c[4][MAX_AXES] = {};
  double th1[4], th4[4];
  const double* ends[4];
  Table Th[4];
  for (int t = 0; t < 4; ++t) {
    const double* sd = seed[t];
    if (rebuilt) {                                          // as candidates()'s
      double Tk[16];
      canonical_input(M, false, T_0_end[t], sd, Tk, seed_c[t]);
      kernel_end(K, F, Tk, E[t]);
      sd = seed_c[t];
    } else {
      kernel_end(K, F, T_0_end[t], E[t]);
    }
    ends[t] = E[t];
    th1[t] = sd[0] + param(K, 0, 4);
    th4[t] = sd[3] + param(K, 3, 4);
    Th[t] = Table{Q[t], n};
  }
  spherical_wrist(K, ends, th1, th4, Th, k);
  for (int t = 0; t < 4; ++t) {
    joint_values_of(Q[t], k[t], K, true);
    if (rebuilt) canonical_output(M, false, Q[t], k[t]);
  }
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
