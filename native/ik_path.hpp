// Branch continuity along a Cartesian path (dh_kinematics.motion.path): every closed-form
// solution of each target, then, from the start configuration, the sequence that reaches the
// most targets with every joint step within its bound and, among those, the smallest sum of
// squared joint steps: a shortest path over the solution sets (a layered graph), not a greedy
// choice of the solution nearest the previous one.
#pragma once

#include <cmath>
#include <vector>

#include "ik_analytic.hpp"
#include "parallel.hpp"

namespace dhk {

// The solution sets of the N targets T (N, 4, 4): into S (N, MAX_SOLUTIONS, n) and count
// (N,), each as solutions() gives it (seed: the start, its 2 pi shifts undone below), a joint
// held at v where free >= 0; split over threads from min_parallel targets. False if the pool
// could not run.
inline bool path_solution_sets(Kernel K, const Model& M, const double* T, long N,
                               const double* q_start, const double* lo, const double* hi,
                               double tol_p, double tol_o, bool position_only, long free,
                               double v, long min_parallel, double* S, long* count) {
  long n = M.n;
  return parallel_for(N, min_parallel, [&](long, long a, long b) {
    double ep[MAX_SOLUTIONS], eo[MAX_SOLUTIONS];
    bool inside[MAX_SOLUTIONS];
    for (long k = a; k < b; ++k) {
      long m = solutions(K, M, T + 16 * k, q_start, lo, hi, tol_p, tol_o, position_only, false,
                         S + k * MAX_SOLUTIONS * n, ep, eo, inside, free, v, true);
      count[k] = m < 0 ? 0 : m;
    }
  });
}

// q's revolute joints shifted by the multiple of 2 pi nearest prev (the continuous
// representation), into w; whether w is within [lo, hi] and each |w_i - prev_i| <= jump_i.
inline bool continued(const double* q, const double* prev, const double* lo, const double* hi,
                      const double* jump, const Model& M, double* w, double& cost) {
  cost = 0.0;
  for (long i = 0; i < M.n; ++i) {
    double x = q[i];
    if (!M.prismatic(i)) x += TWO_PI * round_even((prev[i] - x) * INV_TWO_PI);
    double d = x - prev[i];
    if (!(lo[i] <= x && x <= hi[i] && std::fabs(d) <= jump[i])) return false;
    w[i] = x;
    cost += d * d;
  }
  return true;
}

// The continuous path through the solution sets (S, count: path_solution_sets') from
// q_start: into Q (N, n) its first `reached` rows, the number returned (0: not even the first
// target). Costs and choices per solution are kept for every target (N * MAX_SOLUTIONS).
inline long continuous_path(const Model& M, const double* S, const long* count, long N,
                            const double* q_start, const double* lo, const double* hi,
                            const double* jump, double* Q) {
  long n = M.n, W = MAX_SOLUTIONS;
  std::vector<double> value(N * W * n), cost(N * W, INF);
  std::vector<long> from(N * W, -1);
  long reached = 0;
  for (long k = 0; k < N; ++k) {
    bool any = false;
    for (long j = 0; j < count[k]; ++j) {
      const double* q = S + (k * W + j) * n;
      double* best = &value[(k * W + j) * n];
      double w[MAX_AXES], c;
      long preds = k == 0 ? 1 : count[k - 1];
      for (long i = 0; i < preds; ++i) {
        double before = k == 0 ? 0.0 : cost[(k - 1) * W + i];
        if (!(before < INF)) continue;
        const double* prev = k == 0 ? q_start : &value[((k - 1) * W + i) * n];
        if (!continued(q, prev, lo, hi, jump, M, w, c) || !(before + c < cost[k * W + j]))
          continue;
        cost[k * W + j] = before + c;
        from[k * W + j] = i;
        std::copy(w, w + n, best);
        any = true;
      }
    }
    if (!any) break;
    reached = k + 1;
  }
  if (reached == 0) return 0;
  long j = 0;
  for (long i = 1; i < count[reached - 1]; ++i)
    if (cost[(reached - 1) * W + i] < cost[(reached - 1) * W + j]) j = i;
  for (long k = reached - 1; k >= 0; --k) {
    std::copy(&value[(k * W + j) * n], &value[(k * W + j) * n] + n, Q + k * n);
    j = from[k * W + j];
  }
  return reached;
}

}  // namespace dhk
