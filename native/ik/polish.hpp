// The real arm from the ideal one's answers: Newton's method on the robot's own chain from
// each candidate of the ideal arm (plan.hpp), to machine precision. A calibrated arm's axes
// are within a fraction of a degree and a millimetre of the family's pattern, its solutions
// within as much of the ideal arm's: two or three steps reach them. Four candidates go
// through each step at once, one in each lane of trig::V4 (the FK product is chain.hpp's
// link_step over lanes, as the batch's FK check runs it).
#pragma once

#include <cmath>

#include "ik/lanes.hpp"
#include "ik/families.hpp"
#include "tolerances.hpp"

namespace dhk {

// One Newton step of four 6R candidates: q (6 lanes, one candidate per lane) against the
// target Tt; into dq the damped step (J^T J + (LAMBDA_0 |e|^2 / 2 + ROUND_OFF) I) dq = J^T e
// (lm_attempt's damping, which vanishes at the solution: Newton's own step there, J being
// square), into err each lane's largest residual component. The residual is (p_t - p, the
// vector of R_t R^T's skew part: sin(angle) times its axis).
template <class V>
DHK_INLINE void newton_step(const Model& M, const double* Tt, const V* q, V* dq, V& err) {
  using namespace trig;
  V Z[7][3], O[7][3], P[3][4];
  for (int r = 0; r < 3; ++r)
    for (int j = 0; j < 4; ++j) P[r][j] = splat<V>(r == j ? 1.0 : 0.0);
  for (int r = 0; r < 3; ++r) {
    Z[0][r] = P[r][2];
    O[0][r] = P[r][3];
  }
  for (int i = 0; i < 6; ++i) {
    const double* row = M.row(i);
    bool prismatic = row[PRISMATIC_COLUMN] != 0.0;
    V theta = prismatic ? splat<V>(row[4]) : q[i] + row[4];
    V d = prismatic ? q[i] + row[3] : splat<V>(row[3]);
    V st, ct;
    sincos_lanes(theta, st, ct);
    for (int r = 0; r < 3; ++r) {
      link_step(P[r][0], P[r][1], P[r][2], P[r][3], ct, st, d, row, M.modified);
      Z[i + 1][r] = P[r][2];
      O[i + 1][r] = P[r][3];
    }
  }
  V E[3][4];                                            // the end frame: P T_tool
  for (int r = 0; r < 3; ++r)
    for (int j = 0; j < 4; ++j) {
      if (!M.has_tool) {
        E[r][j] = P[r][j];
        continue;
      }
      const double* T = M.T_tool;
      E[r][j] = P[r][0] * T[j] + P[r][1] * T[4 + j] + P[r][2] * T[8 + j] +
                (j == 3 ? P[r][3] : splat<V>(0.0));
    }
  V e[6], R[3][3];
  for (int r = 0; r < 3; ++r) {
    e[r] = Tt[4 * r + 3] - E[r][3];
    for (int c = 0; c < 3; ++c)
      R[r][c] = Tt[4 * r] * E[c][0] + Tt[4 * r + 1] * E[c][1] + Tt[4 * r + 2] * E[c][2];
  }
  e[3] = 0.5 * (R[2][1] - R[1][2]);
  e[4] = 0.5 * (R[0][2] - R[2][0]);
  e[5] = 0.5 * (R[1][0] - R[0][1]);
  err = abs_of(e[0]);
  V damping = e[0] * e[0];
  for (int r = 1; r < 6; ++r) {
    err = max_of(err, abs_of(e[r]));
    damping = damping + e[r] * e[r];
  }
  damping = (0.5 * LAMBDA_0) * damping + ROUND_OFF;
  V J[6][6], p[3] = {E[0][3], E[1][3], E[2][3]};       // J[i]: column i
  for (int i = 0; i < 6; ++i) {
    int f = M.modified ? i + 1 : i;
    jacobian_column(Z[f], O[f], p, M.row(i)[PRISMATIC_COLUMN] != 0.0, J[i]);
  }
  V L[6][6], g[6], inv[6];                      // Cholesky of J^T J + damping I; 1 / L_ii
  for (int i = 0; i < 6; ++i) {
    g[i] = J[i][0] * e[0];
    for (int r = 1; r < 6; ++r) g[i] = g[i] + J[i][r] * e[r];
    for (int j = 0; j <= i; ++j) {
      V h = J[i][0] * J[j][0];
      for (int r = 1; r < 6; ++r) h = h + J[i][r] * J[j][r];
      if (i == j) h = h + damping;
      for (int k = 0; k < j; ++k) h = h - L[i][k] * L[j][k];
      if (i == j) {
        L[i][i] = sqrt_of(max_of(h, splat<V>(ROUND_OFF)));
        inv[i] = 1.0 / L[i][i];
      } else {
        L[i][j] = h * inv[j];
      }
    }
  }
  for (int i = 0; i < 6; ++i) {                         // L y = g, L^T dq = y
    V s = g[i];
    for (int k = 0; k < i; ++k) s = s - L[i][k] * dq[k];
    dq[i] = s * inv[i];
  }
  for (int i = 5; i >= 0; --i) {
    V s = dq[i];
    for (int k = i + 1; k < 6; ++k) s = s - L[k][i] * dq[k];
    dq[i] = s * inv[i];
  }
}

// Candidates c .. c + 3 of the k rows of Q (6 joint values each) polished in place: each lane
// takes steps until its residual is within POLISH_TOL, at round-off, or foretold to be so
// after the next step (the error squares from step to step: that step is taken, its FK left
// to the check); or until POLISH_STALL steps in a row gained less than a tenth (a branch the
// real arm does not have at that pose); at most POLISH_ITERATIONS steps. Returns a bit per
// lane (bit l: candidate c + l) that converged.
DHK_CLONES inline int polish_four(const Model& M, const double* Tt, double* Q, long k, long c) {
  using namespace trig;
  V4 q[6], dq[6], err, prev = splat<V4>(INF), slow = splat<V4>(0.0);
  M4 done = V4{} != V4{}, converged = done;
  for (int i = 0; i < 6; ++i) q[i] = lanes(Q + i, c, k, 0.0, 6);
  for (int l = 0; l < 4; ++l)
    if (c + l >= k) done[l] = -1;                      // padding lanes take no steps
  for (long it = 0; it < POLISH_ITERATIONS && !all_of(done); ++it) {
    newton_step<V4>(M, Tt, q, dq, err);
    slow = sel(err > 0.9 * prev, slow + 1.0, splat<V4>(0.0));
    M4 met = (err <= POLISH_TOL) | ((err > 0.5 * prev) & (prev < ROUND_OFF));
    converged = converged | (met & ~done);
    done = done | met | (slow >= POLISH_STALL);
    V4 ratio = err / prev;
    for (int i = 0; i < 6; ++i) q[i] = sel(done, q[i], q[i] + dq[i]);
    M4 last = and_not((err < ROUND_OFF) & (ratio * ratio * prev < POLISH_LAST_STEP), done);
    converged = converged | last;
    done = done | last;
    prev = err;
  }
  for (int i = 0; i < 6; ++i) put_lanes(Q + i, c, k, q[i], 6);
  int bits = 0;
  for (int l = 0; l < 4 && c + l < k; ++l)
    if (converged[l]) bits |= 1 << l;
  return bits;
}

// Each of the k rows of Q (6 joint values) polished, four at a time (polish_four). A row whose
// steps stalled (near a singular configuration, or at a branch the real arm lacks there) takes
// up to POLISH_SEARCH_ITERATIONS more damped steps (lm_attempt) from where it stopped, and is
// dropped (NaN) unless it then is within POLISH_KEEP of the target: a near miss of a fold is
// no solution. The FK check then keeps or drops each row as it would any candidate.
inline void polish_rows(const Model& M, const double* T_0_end, double* Q, long k) {
  int ok = 0;
  for (long c = 0; c < k; c += 4) ok |= polish_four(M, T_0_end, Q, k, c) << c;
  if (ok == (1 << k) - 1) return;
  static constexpr double w[6] = {1.0, 1.0, 1.0, 1.0, 1.0, 1.0};
  static constexpr double lo[6] = {-INF, -INF, -INF, -INF, -INF, -INF};
  static constexpr double hi[6] = {INF, INF, INF, INF, INF, INF};
  Scratch s(M);
  for (long t = 0; t < k; ++t) {
    if ((ok >> t) & 1) continue;
    double* q = Q + 6 * t;
    Attempt r = lm_attempt(q, M, T_0_end, lo, hi, w, POLISH_TOL, POLISH_TOL, false,
                           POLISH_SEARCH_ITERATIONS, s);
    if (!r.converged && !(r.ep <= POLISH_KEEP && r.eo <= POLISH_KEEP))
      for (int i = 0; i < 6; ++i) q[i] = NAN;
  }
}

}  // namespace dhk
