// Numerical IK: the pose error and damped least-squares (Levenberg-Marquardt) attempts, with
// restarts, 2 pi shifts into the limits and the final FK check. The method is documented in
// dh_kinematics.ik.numeric; the FK product, the Jacobian and the log map are the chain's and
// the transforms' kernels.
#pragma once

#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "chain.hpp"
#include "tolerances.hpp"
#include "trig.hpp"

namespace dhk {

constexpr double TWO_PI = 2.0 * M_PI;
constexpr double INV_TWO_PI = 1.0 / TWO_PI;
constexpr long MAX_JOINTS_SHIFTED = 16;     // shift_into_limits' size (closed forms: <= 7)
constexpr double INF = std::numeric_limits<double>::infinity();
// Damping factor lambda_0 of W_N = lambda_0 E I (Chan & Lawrence 1988, RTB's "chan" LM).
constexpr double LAMBDA_0 = 0.1;

// The residual of the pose T against the target Tt: d = p_t - p (3) and R = R_t R^T (3 x 3).
inline void residual(const double* T, const double* Tt, double* d, double* R) {
  for (int r = 0; r < 3; ++r) {
    d[r] = Tt[4 * r + 3] - T[4 * r + 3];
    for (int c = 0; c < 3; ++c)
      R[3 * r + c] = (Tt[4 * r] * T[4 * c] + Tt[4 * r + 1] * T[4 * c + 1]
                      + Tt[4 * r + 2] * T[4 * c + 2]);
  }
}

// e = (p_t - p, r(R_t R^T)) into e (6); returns |e_p| in ep, |e_o| in eo.
inline void pose_error_into(const double* T, const double* Tt, double* e, double& ep,
                            double& eo) {
  double tmp3[9], aa[4];
  residual(T, Tt, e, tmp3);
  axis_angle_from_matrix(m3(tmp3), aa);
  for (int r = 0; r < 3; ++r) e[3 + r] = aa[r] * aa[3];
  ep = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
  eo = std::fabs(aa[3]);
}

// Solve H x = g (n x n, symmetric positive definite) by Cholesky into L; false if not SPD.
inline bool solve_spd(const double* H, const double* g, double* L, double* x, long n) {
  for (long i = 0; i < n; ++i)
    for (long j = 0; j <= i; ++j) {
      double s = H[i * n + j];
      for (long k = 0; k < j; ++k) s -= L[i * n + k] * L[j * n + k];
      if (i == j) {
        if (s <= 0.0) return false;
        L[i * n + i] = std::sqrt(s);
      } else {
        L[i * n + j] = s / L[j * n + j];
      }
    }
  for (long i = 0; i < n; ++i) {          // L y = g
    double s = g[i];
    for (long k = 0; k < i; ++k) s -= L[i * n + k] * x[k];
    x[i] = s / L[i * n + i];
  }
  for (long i = n - 1; i >= 0; --i) {     // L^T x = y
    double s = x[i];
    for (long k = i + 1; k < n; ++k) s -= L[k * n + i] * x[k];
    x[i] = s / L[i * n + i];
  }
  return true;
}

// Scratch arrays of one solver thread, sized for a model once: on the stack for arms of up to
// a dozen joints (no allocation per call), on the heap beyond.
struct Scratch {
  static constexpr long INLINE = 640;
  double inline_[INLINE];
  std::vector<double> heap;
  double *frames, *J, *H, *L, *g, *dq, *e, *q;
  explicit Scratch(const Model& M) {
    long n = M.n, need = 16 * M.frames() + 6 * n + 2 * n * n + 3 * n + 6;
    double* p = inline_;
    if (need > INLINE) {
      heap.resize(need);
      p = heap.data();
    }
    frames = p;
    J = frames + 16 * M.frames();
    H = J + 6 * n;
    L = H + n * n;
    g = L + n * n;
    dq = g + n;
    e = dq + n;
    q = e + 6;
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
};

// |e_p| of the pose T against Tt, and the residual rotation's angle as atan2(s, c) (s >= 0):
// the parts of pose_error_into's norms, so that the angle's atan2 is taken only where it is
// needed (see within_angle).
inline void error_parts(const double* T, const double* Tt, double& ep, double& s, double& c) {
  double d[3], R[9];
  residual(T, Tt, d, R);
  double vx = R[7] - R[5], vy = R[2] - R[6], vz = R[3] - R[1];
  c = 0.5 * (R[0] + R[4] + R[8] - 1.0);
  s = 0.5 * std::sqrt(vx * vx + vy * vy + vz * vz);
  ep = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

// atan2(s, c) <= tol for s >= 0, mostly without the atan2: atan x <= x, so s <= c tol with
// c > 0 is enough (where it is not, atan2 decides).
inline bool within_angle(double s, double c, double tol) {
  return (c > 0.0 && s <= c * tol) || std::atan2(s, c) <= tol;
}

// (|e_p|, |e_o|) of the end frame of q against Tt.
inline void end_error_into(const double* q, const Model& M, const double* Tt, Scratch& s,
                           double& ep, double& eo) {
  fk_into(q, M, s.frames);
  pose_error_into(s.frames + 16 * (M.frames() - 1), Tt, s.e, ep, eo);
}

struct Attempt {
  double ep, eo;
  long iterations;
  bool converged;
};

// One damped least-squares attempt, updating q (n) in place. Each step solves
// (J^T W J + lambda_0 E I) dq = J^T W e with E = e^T W e / 2, W = diag(w): damping that
// vanishes at the solution. Revolute joints move freely (limits are met by 2 pi shifts
// afterwards); prismatic joints are clipped into [lo, hi].
inline Attempt lm_attempt(double* q, const Model& M, const double* Tt, const double* lo,
                          const double* hi, const double* w, double tol_p, double tol_o,
                          bool position_only, long max_iterations, Scratch& s) {
  long n = M.n, m = M.frames();
  double* J = s.J;
  double* H = s.H;
  double* e = s.e;
  long it = 0;
  while (true) {
    fk_into(q, M, s.frames);
    double ep, eo;
    pose_error_into(s.frames + 16 * (m - 1), Tt, e, ep, eo);
    if (ep <= tol_p && (position_only || eo <= tol_o)) return {ep, eo, it, true};
    if (it >= max_iterations || !(std::isfinite(ep) && std::isfinite(eo)))
      return {ep, eo, it, false};
    it += 1;
    double E = 0.0;
    for (int r = 0; r < 6; ++r) E += 0.5 * w[r] * e[r] * e[r];
    jacobian_into(s.frames, m, M, J);
    for (long i = 0; i < n; ++i) {
      double v = 0.0;
      for (int r = 0; r < 6; ++r) v += J[r * n + i] * w[r] * e[r];
      s.g[i] = v;
      for (long j = 0; j <= i; ++j) {
        v = 0.0;
        for (int r = 0; r < 6; ++r) v += J[r * n + i] * w[r] * J[r * n + j];
        H[i * n + j] = v;
        H[j * n + i] = v;
      }
      H[i * n + i] += LAMBDA_0 * E + ROUND_OFF;
    }
    if (!solve_spd(H, s.g, s.L, s.dq, n)) return {ep, eo, it, false};
    for (long i = 0; i < n; ++i) {
      q[i] += s.dq[i];
      if (M.prismatic(i)) q[i] = std::min(std::max(q[i], lo[i]), hi[i]);
    }
  }
}

// One joint's 2 pi shift, lane by lane (double, or four candidates' values as trig::V4): into
// w the value v + 2 pi k within [lo, hi] nearest the seed (prismatic: v itself), into near
// just the one nearest the seed; the mask says where w is valid (v finite, some turn fits, a
// prismatic v within its limits). A value within AT_LIMIT past a limit is at the limit (w is
// put on it): a solution at a joint's end stop is within its limits whatever the rounding of
// the kernel that found it.
template <class V, class Mask>
DHK_INLINE Mask shift_lane(V v, V seed, V lo, V hi, Mask prismatic, V& w, V& near) {
  using namespace trig;
  V zero = splat<V>(0.0), lo_ = lo - AT_LIMIT, hi_ = hi + AT_LIMIT;
  V k0 = sel(prismatic, zero, round_even((seed - v) * INV_TWO_PI));
  V k_lo = sel(prismatic, zero, ceil_of((lo_ - v) * INV_TWO_PI));
  V k_hi = sel(prismatic, zero, floor_of((hi_ - v) * INV_TWO_PI));
  near = v + k0 * TWO_PI;
  w = min_of(max_of(v + min_of(max_of(k0, k_lo), k_hi) * TWO_PI, lo), hi);  // a limit's rounding
  auto fits = (lo_ <= v) & (v <= hi_);
  return (v - v == 0.0) & (k_lo <= k_hi) & (fits | !prismatic);             // v - v: finite
}

// Whether v, within [lo, hi] and within pi of the seed, needs no 2 pi shift: k = 0 is then
// the nearest turn (round_even(x) = 0 for |x| <= 1/2) and in the limits, so shift_lane gives
// v itself (w = near = v, valid). Lanes as shift_lane's.
template <class V> DHK_INLINE auto stays_put(V v, double seed, double lo, double hi) {
  return (lo <= v) & (v <= hi) & (trig::abs_of(seed - v) <= M_PI);
}

// The closed forms' shift, without a data-dependent branch: each revolute joint of q by the
// multiple of 2 pi that puts it within [lo, hi] nearest the seed, and true; or, when some
// joint has no such shift (or is not finite), each just nearest the seed, and false.
inline bool shift_into_limits(double* q, const double* seed, const double* lo, const double* hi,
                              const Model& M) {
  // most candidates need no shift (stays_put: exactly what the loop below would give)
  bool unshifted = true;
  for (long i = 0; i < M.n; ++i) unshifted &= stays_put(q[i], seed[i], lo[i], hi[i]);
  if (unshifted) return true;
  double near[MAX_JOINTS_SHIFTED], w[MAX_JOINTS_SHIFTED];
  bool all = true;
  for (long i = 0; i < M.n; ++i)
    all &= shift_lane(q[i], seed[i], lo[i], hi[i], M.prismatic(i), w[i], near[i]);
  std::copy(all ? w : near, (all ? w : near) + M.n, q);
  return all;
}

// shift_into_limits of each row of Q (k, n), k <= MAX_ROWS_SHIFTED, its result into inside:
// each joint's column, four rows at a time.
constexpr long MAX_ROWS_SHIFTED = 16;
DHK_CLONES inline void shift_rows_into_limits(double* Q, long k, const double* seed,
                                              const double* lo, const double* hi,
                                              const Model& M, bool* inside) {
  using namespace trig;
  constexpr long B = MAX_ROWS_SHIFTED / 4;
  long n = M.n, blocks = (k + 3) / 4;
  V4 col[MAX_JOINTS_SHIFTED][B], w[MAX_JOINTS_SHIFTED][B], near[MAX_JOINTS_SHIFTED][B];
  M4 yes = V4{} == V4{}, unshifted = yes, ok[B], stays[MAX_JOINTS_SHIFTED][B];
  for (long i = 0; i < n; ++i)
    for (long b = 0; b < blocks; ++b) {
      col[i][b] = lanes(Q + i, 4 * b, k, seed[i], n);      // padded with the seed
      stays[i][b] = stays_put(col[i][b], seed[i], lo[i], hi[i]);
      unshifted &= stays[i][b];
    }
  if (all_of(unshifted)) {
    for (long c = 0; c < k; ++c) inside[c] = true;
    return;
  }
  for (long b = 0; b < blocks; ++b) ok[b] = yes;
  for (long i = 0; i < n; ++i) {
    M4 prismatic = splat<V4>(M.prismatic(i) ? 1.0 : 0.0) != 0.0;
    for (long b = 0; b < blocks; ++b) {
      if (all_of(stays[i][b])) continue;   // stays_put: the formula's answer is v
      ok[b] &= shift_lane(col[i][b], splat<V4>(seed[i]), splat<V4>(lo[i]), splat<V4>(hi[i]),
                          prismatic, w[i][b], near[i][b]);
    }
  }
  for (long i = 0; i < n; ++i)
    for (long b = 0; b < blocks; ++b) {
      if (all_of(stays[i][b])) continue;          // q as it is
      put_lanes(Q + i, 4 * b, k, sel(ok[b], w[i][b], near[i][b]), n);
    }
  for (long c = 0; c < k; ++c) inside[c] = ok[c / 4][c % 4] != 0;
}

// Order key of a solution (smaller first): squared distance to the seed, or with
// farthest_from_limits minus the smallest margin to a limit relative to the joint's range.
inline double solution_score(const double* q, const double* seed, const double* lo,
                             const double* hi, long n, bool farthest_from_limits) {
  if (farthest_from_limits) {
    double sc = INF;
    for (long i = 0; i < n; ++i) {
      double span = std::max(hi[i] - lo[i], ROUND_OFF);
      sc = std::min(sc, std::min(q[i] - lo[i], hi[i] - q[i]) / span);
    }
    return -sc;
  }
  double sc = 0.0;
  for (long i = 0; i < n; ++i) sc += (q[i] - seed[i]) * (q[i] - seed[i]);
  return sc;
}

// Attempt k's start: uniform within [lo, hi], the same for a given (rs_base, k). The stream
// is MT19937 seeded with (rs_base + 7919 k) mod 2^32, doubles as numpy's legacy random().
inline void random_start(const double* lo, const double* hi, int64_t rs_base, int64_t k,
                         double* q, long n) {
  int64_t s = (rs_base + 7919 * k) % 4294967296LL;
  if (s < 0) s += 4294967296LL;                 // Python's modulo
  std::mt19937 g(static_cast<uint32_t>(s));
  for (long i = 0; i < n; ++i) {
    uint32_t a = g() >> 5, b = g() >> 6;
    double u = (a * 67108864.0 + b) / 9007199254740992.0;
    q[i] = lo[i] + u * (hi[i] - lo[i]);
  }
}

struct Solve {
  double ep, eo;
  long iterations, next;
  bool ok;
};

// Attempts first .. last - 1 (0: the seed, k: random_start k) until one succeeds: converged,
// shifted into the limits nearest the seed (shift_into_limits, the closed forms' shift) and
// re-checked with FK. q_out gets the answer or, without success, the attempt with the
// smallest residual (not within the limits; a converged one shifted just nearest the seed).
inline Solve lm_solve(const double* seed, const Model& M, const double* Tt, const double* lo,
                      const double* hi, const double* w, double tol_p, double tol_o,
                      bool position_only, long max_iterations, int64_t first, int64_t last,
                      int64_t rs_base, double* q_out, Scratch& s) {
  long n = M.n;
  double* q = s.q;
  for (long i = 0; i < n; ++i) q_out[i] = seed[i];
  double best_ep = INF, best_eo = INF;
  long iters = 0;
  for (int64_t k = first; k < last; ++k) {
    if (k == 0) {
      for (long i = 0; i < n; ++i) q[i] = seed[i];
    } else {
      random_start(lo, hi, rs_base, k, q, n);
    }
    Attempt a = lm_attempt(q, M, Tt, lo, hi, w, tol_p, tol_o, position_only, max_iterations, s);
    iters += a.iterations;
    double ep = a.ep, eo = a.eo;
    if (a.converged && shift_into_limits(q, seed, lo, hi, M)) {
      end_error_into(q, M, Tt, s, ep, eo);
      if (ep <= tol_p && (position_only || eo <= tol_o)) {
        for (long i = 0; i < n; ++i) q_out[i] = q[i];
        return {ep, eo, iters, k + 1, true};
      }
    }
    if (ep + eo < best_ep + best_eo) {
      for (long i = 0; i < n; ++i) q_out[i] = q[i];
      best_ep = ep;
      best_eo = eo;
    }
  }
  return {best_ep, best_eo, iters, last, false};
}

}  // namespace dhk
