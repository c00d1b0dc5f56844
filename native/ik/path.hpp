// Branch continuity along a Cartesian path (dh_kinematics.motion.path): every closed-form
// solution of each target, then, from the start configuration, the sequence that reaches the
// most targets with every joint step within its bound and, among those, the smallest sum of
// squared joint steps: a shortest path over the solution sets (a layered graph), not a greedy
// choice of the solution nearest the previous one.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "ik/analytic.hpp"
#include "ik/batch.hpp"
#include "parallel.hpp"

namespace dhk {

// The solution sets of the N targets T (N, 4, 4): into S (N, MAX_SOLUTIONS, n) and count
// (N,), each as solutions() gives it (seed: the start, its 2 pi shifts undone below), a joint
// held at v where free >= 0; the candidates of four targets at a time where the family runs in
// lanes (ik/batch.hpp: the same candidates); split over threads from min_parallel targets.
// False if the pool could not run.
inline bool path_solution_sets(Kernel K, const Model& M, const double* T, long N,
                               const double* q_start, const double* lo, const double* hi,
                               double tol_p, double tol_o, bool position_only, long free,
                               double v, long min_parallel, double* S, long* count) {
  long n = M.n;
  bool lanes = free < 0 && lanes4::in_lanes(K);
  return parallel_for(N, min_parallel, [&](long, long a, long b) {
    double ep[MAX_SOLUTIONS], eo[MAX_SOLUTIONS];
    bool inside[MAX_SOLUTIONS];
    long k = a;
    if (lanes) {
      double Q[4][MAX_SOLUTIONS * MAX_AXES];
      double* const rows[4] = {Q[0], Q[1], Q[2], Q[3]};
      const double* const seeds[4] = {q_start, q_start, q_start, q_start};
      for (; k + 4 <= b; k += 4) {
        const double* const ends[4] = {T + 16 * k, T + 16 * (k + 1), T + 16 * (k + 2),
                                       T + 16 * (k + 3)};
        long c[4];
        lanes4::candidates(K, M, ends, seeds, rows, c);
        for (int t = 0; t < 4; ++t)
          count[k + t] = solutions_of_candidates(Q[t], c[t], M, ends[t], q_start, lo, hi, tol_p,
                                                 tol_o, position_only, false,
                                                 S + (k + t) * MAX_SOLUTIONS * n, ep, eo,
                                                 inside, true);
      }
    }
    for (; k < b; ++k) {
      long m = solutions(K, M, T + 16 * k, q_start, lo, hi, tol_p, tol_o, position_only, false,
                         S + k * MAX_SOLUTIONS * n, ep, eo, inside, free, v, true);
      count[k] = m < 0 ? 0 : m;
    }
  });
}

// A thread's scratch vector at least `size` long for one call, kept for the next calls unless
// it grew past KEEP bytes (a path of some 10,000 steps): long paths do not pin their memory.
template <class T>
struct ScratchSize {
  static constexpr size_t KEEP = size_t(8) << 20;
  std::vector<T>& v;
  ScratchSize(std::vector<T>& vec, long size) : v(vec) {
    if (long(v.size()) < size) v.resize(size);
  }
  ~ScratchSize() {
    if (v.size() * sizeof(T) > KEEP) std::vector<T>().swap(v);
  }
};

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
  // this thread's, kept between calls: no allocation, no page faults for each path (value and
  // from are read only where cost says they were written)
  thread_local std::vector<double> value, cost;
  thread_local std::vector<long> from;
  ScratchSize<double> keep_value(value, N * W * n), keep_cost(cost, N * W);
  ScratchSize<long> keep_from(from, N * W);
  std::fill(cost.begin(), cost.begin() + N * W, INF);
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

// The first step k of a path whose joint-space midpoint leaves the line (a branch change
// between two close poses moves the tool far off it): Q (K + 1, n) from the start, T (K + 1,
// 4, 4) the start's pose and the targets. The midpoint (q_k + q_{k+1}) / 2 is off when its
// position is farther from the targets' midpoint than the step is long (floor_p at least), or
// its rotation farther from both targets than the step's angle (floor_o at least): on the
// slerp arc it is within half a step of each. -1: none.
inline long first_off_line(const Model& M, const double* Q, const double* T, long K1,
                           double floor_p, double floor_o) {
  long n = M.n;
  constexpr long CHUNK = 32;                     // midpoints put through FK at once
  double mid[CHUNK * MAX_AXES], Es[CHUNK * 16];
  for (long k = 0; k + 1 < K1; ++k) {
    const double *qa = Q + k * n, *Ta = T + 16 * k, *Tb = Ta + 16;
    long c = k % CHUNK;
    if (c == 0) {
      long m = std::min(CHUNK, K1 - 1 - k);
      for (long j = 0; j < m; ++j)
        for (long i = 0; i < n; ++i) mid[j * n + i] = 0.5 * (qa[j * n + i] + qa[(j + 1) * n + i]);
      fk_check_ends(mid, m, M, Es);
    }
    const double* E = Es + 16 * c;
    double step_p, step_o, ea, eb, oa, ob;
    check_errors(Ta, Tb, step_p, step_o);
    check_errors(E, Ta, ea, oa);
    check_errors(E, Tb, eb, ob);
    double off_p = 0.0;
    for (int r = 0; r < 3; ++r) {
      double d = E[4 * r + 3] - 0.5 * (Ta[4 * r + 3] + Tb[4 * r + 3]);
      off_p += d * d;
    }
    if (std::sqrt(off_p) > std::max(step_p, floor_p) ||
        std::min(oa, ob) > std::max(step_o, floor_o))
      return k;
  }
  return -1;
}

// The continuous path through every target's closed-form solutions (path_solution_sets, then
// continuous_path), the sets in this thread's scratch: into Q (N, n) its first `reached` rows,
// the number returned; -1 if the thread pool could not run.
inline long closed_form_path(Kernel K, const Model& M, const double* T, long N,
                             const double* q_start, const double* lo, const double* hi,
                             double tol_p, double tol_o, bool position_only, long free, double v,
                             const double* jump, long min_parallel, double* Q) {
  thread_local std::vector<double> S;
  thread_local std::vector<long> count;
  ScratchSize<double> keep_S(S, N * MAX_SOLUTIONS * M.n);
  ScratchSize<long> keep_count(count, N);
  if (!path_solution_sets(K, M, T, N, q_start, lo, hi, tol_p, tol_o, position_only, free, v,
                          min_parallel, S.data(), count.data()))
    return -1;
  return continuous_path(M, S.data(), count.data(), N, q_start, lo, hi, jump, Q);
}

}  // namespace dhk
