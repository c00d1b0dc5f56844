// Closed-form IK: every solution of a pose, shifted into the limits and checked with FK.
//
// The derivations are in docs/closed_forms.md; dh_kinematics.ik.families recognises the
// structures and dh_kinematics.ik.route chooses a robot's plan, whose code selects the kernel
// here (the axis-form kernels of ik/family/, on the plan's chain). Candidates are joint values
// q: the motion of the joints from q = 0, whatever the table's offsets.
#pragma once

#include "ik/families.hpp"
#include "ik/lanes.hpp"
#include "ik/plan.hpp"
#include "ik/polish.hpp"
#include "tolerances.hpp"

namespace dhk {

// t wrapped into [-pi, pi) (t itself where it is already, as most of atan2's are).
template <class V> DHK_INLINE V wrap_angle(V t) {
  auto inside = (-M_PI <= t) & (t < M_PI);
  return trig::sel(inside, t, t - TWO_PI * floor_of((t + M_PI) / TWO_PI));
}

// Rows 0..k-1 of the candidate table Q (k, n) with their revolute values wrapped as
// wrap_angle does: each joint's column, four rows at a time, the lanes as wrap_angle's formula.
DHK_CLONES inline void joint_values_of(double* Q, long k, const Model& M) {
  using namespace trig;
  long n = M.n;
  for (long i = 0; i < n; ++i) {
    if (M.prismatic(i)) continue;
    for (long b = 0; b < k; b += 4)
      put_lanes(Q + i, b, k, wrap_angle(lanes(Q + i, b, k, 0.0, n)), n);
  }
}

// E = F T_tool (F's rows 0-2 filled, row 3 set here): the end frame of the product F of the
// links, fk_check_end's and fk_check_ends' last step.
inline void with_tool(double* F, const Model& M, double* E) {
  F[12] = 0.0; F[13] = 0.0; F[14] = 0.0; F[15] = 1.0;
  if (M.has_tool)
    affine_product(F, M.T_tool, E);
  else
    std::memcpy(E, F, 16 * sizeof(double));
}

// The end frame E (4 x 4) of q, as fk_into's last frame but with the sines and cosines of
// trig::sincos_n (within 1 ulp of libm's, all joints at once): the batch's FK check of the
// answer it returns. The three rows of the running product T_i^0 are the lanes of its four
// columns, each link multiplied in by link_step, which link_product_cs applies row by row
// (so the same bits).
DHK_CLONES inline void fk_check_end(const double* q, const Model& M, double* E) {
  using namespace trig;
  double theta[MAX_AXES] = {}, d[MAX_AXES], st[MAX_AXES], ct[MAX_AXES];
  for (long i = 0; i < M.n; ++i) link_variables(q[i], M.row(i), theta[i], d[i]);
  sincos_n(theta, st, ct, M.n);
  V4 c0 = {1.0, 0.0, 0.0, 0.0}, c1 = {0.0, 1.0, 0.0, 0.0}, c2 = {0.0, 0.0, 1.0, 0.0}, c3 = {};
  for (long i = 0; i < M.n; ++i)
    link_step(c0, c1, c2, c3, ct[i], st[i], d[i], M.row(i), M.modified);
  double F[16];
  for (int r = 0; r < 3; ++r) {
    F[4 * r] = c0[r];
    F[4 * r + 1] = c1[r];
    F[4 * r + 2] = c2[r];
    F[4 * r + 3] = c3[r];
  }
  with_tool(F, M, E);
}

// fk_check_end of the k rows of Q (k, n), into E (k, 16), four rows at a time: each lane
// of trig::V4 holds one row's running product (row by row of T_i^0) and runs fk_check_end's
// operations on it, so every E is fk_check_end's bit for bit (sin and cos as sincos_n's,
// trig::sincos_lanes).
DHK_CLONES inline void fk_check_ends(const double* Q, long k, const Model& M, double* E) {
  using namespace trig;
  long n = M.n;
  for (long c0 = 0; c0 < k; c0 += 4) {
    V4 ct[MAX_AXES], st[MAX_AXES], d[MAX_AXES];
    for (long i = 0; i < n; ++i) {
      V4 theta;
      for (int l = 0; l < 4; ++l) {
        double t, dv;
        link_variables(Q[std::min(c0 + l, k - 1) * n + i], M.row(i), t, dv);
        theta[l] = t;
        d[i][l] = dv;
      }
      sincos_lanes(theta, st[i], ct[i]);
    }
    V4 P[3][4];                          // P[r][j]: row r, column j of T_i^0, one row per lane
    for (int r = 0; r < 3; ++r)
      for (int j = 0; j < 4; ++j) P[r][j] = splat<V4>(r == j ? 1.0 : 0.0);
    for (long i = 0; i < n; ++i)
      for (int r = 0; r < 3; ++r)
        link_step(P[r][0], P[r][1], P[r][2], P[r][3], ct[i], st[i], d[i], M.row(i),
                  M.modified);
    for (int l = 0; l < 4 && c0 + l < k; ++l) {
      double F[16];
      for (int r = 0; r < 3; ++r)
        for (int j = 0; j < 4; ++j) F[4 * r + j] = P[r][j][l];
      with_tool(F, M, E + 16 * (c0 + l));
    }
  }
}

// (|e_p|, |e_o|) of the pose E against Tt, as pose_error_into's (its angle by trig::atan2).
inline void check_errors(const double* E, const double* Tt, double& ep, double& eo) {
  double s, c;
  error_parts(E, Tt, ep, s, c);
  eo = std::fabs(trig::atan2(s, c));
}

// The k candidates Q of an axis-form kernel as the robot's joint values: polished on M's own
// chain where the plan solved its ideal arm (ik/polish.hpp), revolute values wrapped.
inline void plan_rows_done(const IkPlan* plan, const Model& M, const double* T_0_end, double* Q,
                           long k) {
  if (plan && plan->polish) polish_rows(M, T_0_end, Q, k);
  joint_values_of(Q, k, M);
}

// Raw closed-form joint vectors into Q (MAX_SOLUTIONS, n) of the end pose T_0_end (tool
// removed here); returns their number, or -1 for an unknown code. Revolute values are wrapped
// into [-pi, pi); not yet checked, may repeat at singularities. M.n >= family_joints(kind).
// Candidates of a geometric family, optionally with joint `free` held at `v` (the family then
// describes the other n - 1 joints: a 7-DOF arm's free joint, as IKFast's and EAIK's).
// With a plan (and no joint held), the plan's prepared arm; polished on M's own chain where
// that is the ideal arm of a robot near the family (ik/polish.hpp).
inline long geometric_candidates(long kind, const Model& M, const double* T_0_end,
                                 const double* seed, double* Q, long free = -1, double v = 0.0,
                                 const IkPlan* plan = nullptr) {
  if (M.n > MAX_AXES - 1) return 0;          // the chain arrays' size (families have <= 7)
  const FamilyRow& F = family_kernel(kind);
  if (free >= 0) plan = nullptr;
  IkPlan own;                                // without a plan: the chain made here
  if (!plan) {
    own.family = kind;
    chain_of(M, own.C, free, v);
    prepare_plan(own);
  }
  const IkPlan& P = plan ? *plan : own;
  Motion G = motion_of(P.C, T_0_end);
  long n = M.n, nr = P.C.n;
  double s[MAX_AXES], R[MAX_SOLUTIONS * MAX_AXES];
  for (long i = 0, j = 0; i < n; ++i)
    if (i != free) s[j++] = seed[i];
  double* out = free >= 0 ? R : Q;
  long k;
  if (F.reversed) {                          // G^-1 on the chain read from the end
    double sr[MAX_AXES];
    joints_from_the_end(s, nr, sr);
    k = F.one(P.R, reversed_motion(G), sr, out);
    reverse_rows(out, k, nr);
  } else {
    k = F.one(P.C, G, s, out);
  }
  if (free >= 0)
    for (long row = 0; row < k; ++row)
      for (long i = 0, j = 0; i < n; ++i) Q[row * n + i] = i == free ? v : R[row * nr + j++];
  plan_rows_done(plan, M, T_0_end, Q, k);
  return k;
}

// The kernel's raw joint vectors (see geometric_candidates), or -1 for an unknown family.
inline long candidates(Kernel K, const Model& M, const double* T_0_end, const double* seed,
                       double* Q, long free = -1, double v = 0.0) {
  long n = M.n;
  // the kernels write every row they return, up to their family's joints (a library
  // memset per target otherwise)
  if (n > family_joints(K.family))
    for (long i = 0; i < MAX_SOLUTIONS * n; ++i) Q[i] = 0.0;
  if (family_joints(K.family) < 0) return -1;
  return geometric_candidates(K.family, M, T_0_end, seed, Q, free, v, K.plan);
}

// The answer among m ordered solutions: the first within the limits, else the first (m > 0).
inline long answer_of(const bool* inside, long m) {
  long i = 0;
  while (i < m && !inside[i]) ++i;
  return i < m ? i : 0;
}

// solutions() of the k candidates Q (MAX_SOLUTIONS, n) of T_0_end (candidates()', changed in
// place).
inline long solutions_of_candidates(double* Q, long k, const Model& M, const double* T_0_end,
                                    const double* seed, const double* lo, const double* hi,
                                    double tol_p, double tol_o, bool position_only,
                                    bool farthest_from_limits, double* out, double* ep,
                                    double* eo, bool* inside, bool answer_only) {
  long n = M.n;                          // <= MAX_AXES - 1 (family_joints, plus one held)
  bool shifted[MAX_SOLUTIONS];
  shift_rows_into_limits(Q, k, seed, lo, hi, M, shifted);
  double score[MAX_SOLUTIONS], rs[MAX_SOLUTIONS], rc[MAX_SOLUTIONS];   // rotation (sin, cos)
  double E[MAX_SOLUTIONS * 16];
  fk_check_ends(Q, k, M, E);                      // the batch's check (best_solution)
  long m = 0;
  for (long c = 0; c < k; ++c) {
    const double* q = Q + c * n;
    bool ins = shifted[c];
    double e_p, e_s, e_c;
    error_parts(E + 16 * c, T_0_end, e_p, e_s, e_c);
    if (!(e_p <= tol_p && (position_only || within_angle(e_s, e_c, tol_o)))) continue;
    bool dup = false;                             // within SAME_SOLUTION of one kept
    for (long t = 0; t < m && !dup; ++t) {
      long i = 0;
      while (i < n && std::fabs(out[t * n + i] - q[i]) <= SAME_SOLUTION) ++i;
      dup = i == n;
    }
    if (dup) continue;
    double sc = solution_score(q, seed, lo, hi, n, farthest_from_limits);
    long j = m;                                   // insertion into the ordered list
    while (j > 0 && score[j - 1] > sc) {
      for (long i = 0; i < n; ++i) out[j * n + i] = out[(j - 1) * n + i];
      ep[j] = ep[j - 1]; rs[j] = rs[j - 1]; rc[j] = rc[j - 1]; score[j] = score[j - 1];
      inside[j] = inside[j - 1];
      j -= 1;
    }
    for (long i = 0; i < n; ++i) out[j * n + i] = q[i];
    ep[j] = e_p; rs[j] = e_s; rc[j] = e_c; score[j] = sc; inside[j] = ins;
    m += 1;
  }
  long answer = m > 0 ? answer_of(inside, m) : 0;
  for (long j = 0; j < m; ++j)
    eo[j] = !answer_only || j == answer ? std::fabs(trig::atan2(rs[j], rc[j])) : NAN;
  return m;
}

// Every distinct closed-form solution meeting the tolerances, best first, into out (k, n),
// ep, eo, inside (k each; room for MAX_SOLUTIONS). Each revolute joint is shifted by 2 pi into
// the limits nearest the seed (or, when no shift fits, just nearest the seed), then checked
// with FK (fk_check_end: the batch's check, so both report the same errors). Order: distance
// to the seed, or the normalized margin to the nearest limit (largest first) when
// farthest_from_limits. Returns the number of solutions, or -1 (candidates()'s).
// With answer_only, |e_o| is computed only for the answer (answer_of), NaN for the others:
// the atan2 of each check is mostly not needed.
inline long solutions(Kernel K, const Model& M, const double* T_0_end, const double* seed,
                      const double* lo, const double* hi, double tol_p, double tol_o,
                      bool position_only, bool farthest_from_limits, double* out, double* ep,
                      double* eo, bool* inside, long free = -1, double v = 0.0,
                      bool answer_only = false) {
  double Q[MAX_SOLUTIONS * MAX_AXES];
  long k = candidates(K, M, T_0_end, seed, Q, free, v);
  if (k < 0) return -1;
  return solutions_of_candidates(Q, k, M, T_0_end, seed, lo, hi, tol_p, tol_o, position_only,
                                 farthest_from_limits, out, ep, eo, inside, answer_only);
}

// The first of solutions()'s answers within the limits (closest to the seed), into q_out,
// and its errors; false (errors inf) if there is none. Cheaper: candidates are shifted and
// scored first, then checked with FK in that order, and the first that passes is the answer
// (batches need only that one).
// (best_of_candidates: the same for the k candidates Q of T_0_end, candidates()'s.)
inline bool best_of_candidates(double* Q, long k, const Model& M, const double* T_0_end,
                               const double* seed, const double* lo, const double* hi,
                               double tol_p, double tol_o, bool position_only, double* q_out,
                               double& ep, double& eo) {
  long n = M.n;
  double score[MAX_SOLUTIONS];
  bool inside[MAX_SOLUTIONS];
  shift_rows_into_limits(Q, k, seed, lo, hi, M, inside);
  auto answer = [&](long c) {            // candidate c, if it passes its FK check
    const double* q = Q + n * c;
    double E[16];
    fk_check_end(q, M, E);
    check_errors(E, T_0_end, ep, eo);
    if (!(ep <= tol_p && (position_only || eo <= tol_o))) return false;
    for (long i = 0; i < n; ++i) q_out[i] = q[i];
    return true;
  };
  // the closest first, without sorting: it is almost always the answer (the first of the
  // order below; among equal scores the first candidate, as a stable sort)
  long best = -1;
  double best_score = INF;                // score[best], kept apart for a branch-free loop
  for (long c = 0; c < k; ++c) {
    double sc = score[c] = solution_score(Q + n * c, seed, lo, hi, n, false);
    bool better = inside[c] && sc < best_score;
    best = better ? c : best;
    best_score = trig::sel(better, sc, best_score);
  }
  if (best >= 0 && answer(best)) return true;
  // it failed its check: the others within the limits, closest first
  long order[MAX_SOLUTIONS], m = 0;
  for (long c = 0; c < k; ++c) {
    if (!inside[c] || c == best) continue;
    long j = m++;
    for (; j > 0 && score[order[j - 1]] > score[c]; --j) order[j] = order[j - 1];
    order[j] = c;
  }
  for (long j = 0; j < m; ++j)
    if (answer(order[j])) return true;
  ep = eo = INF;
  return false;
}

inline bool best_solution(Kernel K, const Model& M, const double* T_0_end, const double* seed,
                          const double* lo, const double* hi, double tol_p, double tol_o,
                          bool position_only, double* q_out, double& ep, double& eo) {
  double Q[MAX_SOLUTIONS * MAX_AXES];
  long k = candidates(K, M, T_0_end, seed, Q);
  return best_of_candidates(Q, k, M, T_0_end, seed, lo, hi, tol_p, tol_o, position_only, q_out,
                            ep, eo);
}

}  // namespace dhk
