// The Paden-Kahan subproblems SP1-SP4 (axes are unit vectors through the origin) and the
// deferred atan2 they queue their angles in: written once, every axis-form family is built
// on them (ik/family/).
#pragma once

#include "ik/axes.hpp"

namespace dhk {

// Deferred atan2: a kernel queues each angle's atan2 arguments, solves the whole queue in one
// trig::atan2_n, then reads its angles as offset + si ang_i + sj ang_j (phi +- acos c, a + pi,
// ...: the same roundings as adding the angles at once). Its cosines and sines come from the
// same sides, so no angle is needed before the end.
constexpr long MAX_DEFERRED = 48;
struct Atan2Queue {
  double Y[MAX_DEFERRED], X[MAX_DEFERRED], ang[MAX_DEFERRED];
  long m = 0;
  long add(double y, double x) {
    Y[m] = y;
    X[m] = x;
    return m++;
  }
  void run() {                          // padded to whole blocks of four
    long w = (m + 3) / 4 * 4;
    for (long i = m; i < w; ++i) Y[i] = X[i] = 1.0;
    trig::atan2_n(Y, X, ang, w);
  }
};

// (no member initializers: tables of them are built per target and filled as solved)
struct Lazy {
  long i, j;                           // queue slots, or -1
  double si, sj, offset;
  double of(const Atan2Queue& A) const {       // (offset 0: + 0.0 changes no bit but -0.0's)
    double v = offset + si * (i >= 0 ? A.ang[i] : 0.0);
    return j >= 0 ? v + sj * A.ang[j] : v;
  }
};
inline Lazy lazy(long i, long j = -1, double si = 1.0, double sj = 1.0, double offset = 0.0) {
  return Lazy{i, j, si, sj, offset};
}
inline Lazy known(double v) { return lazy(-1, -1, 1.0, 1.0, v); }

// SP1: the angle turning p about k onto q (their components along k ignored); `fallback`
// when either has none across k (the angle is free there: a singular configuration); also
// its cosine and sine (from the atan2 arguments).
// (sp1_across: from p and q's parts across k, pp and qp)
inline Lazy sp1_across(const Vec& pp, const Vec& qp, const Vec& k, double fallback,
                       Atan2Queue& A, CS& cs) {
  if (dot(pp, pp) < ROUND_OFF_SQ || dot(qp, qp) < ROUND_OFF_SQ) {
    cs = cs_of(fallback);
    return known(fallback);
  }
  double y = dot(k, cross(pp, qp)), x = dot(pp, qp), inv = 1.0 / std::sqrt(x * x + y * y);
  cs = {x * inv, y * inv};
  return lazy(A.add(y, x));
}

inline Lazy sp1_defer(const Vec& p, const Vec& q, const Vec& k, double fallback,
                      Atan2Queue& A, CS& cs) {
  return sp1_across(perp(p, k), perp(q, k), k, fallback, A, cs);
}

inline double sp1(const Vec& p, const Vec& q, const Vec& k, double fallback, CS* cs = nullptr) {
  Atan2Queue A;
  CS own;
  Lazy t = sp1_defer(p, q, k, fallback, A, cs ? *cs : own);
  A.run();
  return t.of(A);
}

// Clamp a cosine that rounding pushed just past +-1; false if it is really out of range.
// With an ideal arm's `slack` (Chain::reach, plan.hpp), a cosine within it of +-1 is moved to
// +-(1 - slack): the ideal arm's fold (an elbow straight, a wrist centre at the edge of reach)
// is not the real arm's, and a start on each side of it lets Newton find the real arm's two
// solutions there, or neither where it does not reach.
inline bool cosine(double& c, double slack = EPS) {
  if (c > 1.0 + slack || c < -1.0 - slack || !std::isfinite(c)) return false;
  if (slack > EPS) {
    if (std::fabs(c) > 1.0 - slack) c = std::copysign(1.0 - slack, c);
    return true;
  }
  c = std::min(1.0, std::max(-1.0, c));
  return true;
}

// Both angles phi +- acos(c) into t, phi = atan2(y, x), with their (cos, sin) (one when they
// coincide); returns their number. (pair_defer_r: with r = |(x, y)| known; pair_about: with
// phi known, its (cos, sin) cp, sp.)
inline int pair_about(Lazy phi, double cp, double sp, double c, Atan2Queue& A, Lazy t[2],
                      CS cs[2]) {
  double sa = std::sqrt((1 - c) * (1 + c));
  long a = A.add(sa, c);                              // acos c = atan2(sin, c)
  t[0] = lazy(phi.i, a, 1.0, 1.0, phi.offset);
  cs[0] = {cp * c - sp * sa, sp * c + cp * sa};
  if (c == 1.0) return 1;                             // acos c = 0
  t[1] = lazy(phi.i, a, 1.0, -1.0, phi.offset);
  cs[1] = {cp * c + sp * sa, sp * c - cp * sa};
  return 2;
}

inline int pair_defer_r(double y, double x, double r, double c, Atan2Queue& A, Lazy t[2],
                        CS cs[2]) {
  double inv = 1.0 / r, cp = r > 0 ? x * inv : 1.0, sp = r > 0 ? y * inv : 0.0;
  return pair_about(lazy(A.add(y, x)), cp, sp, c, A, t, cs);
}

inline int pair_defer(double y, double x, double c, Atan2Queue& A, Lazy t[2], CS cs[2]) {
  return pair_defer_r(y, x, std::sqrt(x * x + y * y), c, A, t, cs);
}

// The angles of a deferred pair into t.
inline int pair_of(int m, const Lazy L[2], const Atan2Queue& A, double t[2]) {
  for (int j = 0; j < m; ++j) t[j] = L[j].of(A);
  return m;
}

// The eager form of a subproblem's deferred pair (defer(A, L, cs) -> their number): angles
// into t.
template <class Defer> inline int pair_now(Defer defer, double t[2]) {
  Atan2Queue A;
  Lazy L[2];
  CS cs[2];
  int m = defer(A, L, cs);
  A.run();
  return pair_of(m, L, A, t);
}

// SP2: (t1, t2) with rot(k1, t1) rot(k2, t2) p = q, k1 and k2 not parallel; 0-2 pairs. The
// middle vector c = rot(k2, t2) p = rot(k1, -t1) q has k1 . c = k1 . q, k2 . c = k2 . p and
// |c| = |p|: c = a k1 + b k2 + g (k1 x k2). t1 = fallback1 where c lies along k1. With an
// ideal arm's `slack` (cosine()'s), g^2 within slack |p|^2 / |k1 x k2|^2 of 0 gives a start on
// each side of the fold (g^2 = that bound).
inline int sp2_defer(const Vec& p, const Vec& q, const Vec& k1, const Vec& k2, double fallback1,
                     Atan2Queue& A, Lazy L1[2], Lazy L2[2], CS cs1[2], CS cs2[2],
                     double slack = EPS) {
  double k12 = dot(k1, k2), k1q = dot(k1, q), k2p = dot(k2, p), pp = dot(p, p);
  Vec n = cross(k1, k2);
  double nn = dot(n, n);
  if (nn < SINGULAR_SIN_SQ) return 0;
  double inv = 1.0 / nn;
  double a = (k1q - k12 * k2p) * inv;
  double b = (k2p - k12 * k1q) * inv;
  double g2 = (pp - a * a - b * b - 2.0 * a * b * k12) * inv;
  if (slack > EPS) {
    double fold = slack * pp * inv;
    if (g2 < -fold) return 0;
    g2 = std::max(g2, fold);
  }
  if (g2 < -EPS * std::max(1.0, pp)) return 0;
  double g = std::sqrt(std::max(0.0, g2));
  int count = g > 0.0 ? 2 : 1;
  // the parts across the axes: of p (k_2) and q (k_1) once; c's from k_2 . c = k_2 . p and
  // k_1 . c = k_1 . q
  Vec p2 = p - k2p * k2, q1 = q - k1q * k1;
  for (int j = 0; j < count; ++j) {
    Vec c = a * k1 + b * k2 + (j == 0 ? g : -g) * n;
    L2[j] = sp1_across(p2, c - k2p * k2, k2, 0.0, A, cs2[j]);
    L1[j] = sp1_across(c - k1q * k1, q1, k1, fallback1, A, cs1[j]);
  }
  return count;
}

// SP3: t with |rot(k, t) p - q| = d; 0-2.
inline int sp3_defer(const Vec& p, const Vec& q, const Vec& k, double d, Atan2Queue& A,
                     Lazy t[2], CS cs[2], double slack = EPS) {
  Vec pp = perp(p, k), qp = perp(q, k);
  double np = norm(pp), nq = norm(qp), dk = dot(k, p - q);
  if (np < ROUND_OFF || nq < ROUND_OFF) return 0;
  double c = (np * np + nq * nq + dk * dk - d * d) / (2.0 * np * nq);
  if (!cosine(c, slack)) return 0;
  return pair_defer(dot(k, cross(pp, qp)), dot(pp, qp), c, A, t, cs);
}

inline int sp3(const Vec& p, const Vec& q, const Vec& k, double d, double t[2]) {
  return pair_now([&](Atan2Queue& A, Lazy* L, CS* cs) { return sp3_defer(p, q, k, d, A, L, cs); },
                  t);
}

// SP4: t with h . rot(k, t) p = d; 0-2. rot(k, t) p = (k . p) k + cos t p_perp + sin t k x p.
inline int sp4_defer(const Vec& h, const Vec& p, const Vec& k, double d, Atan2Queue& A,
                     Lazy t[2], CS cs[2], double slack = EPS) {
  double A_ = dot(h, perp(p, k)), B = dot(h, cross(k, p));
  double R = trig::norm2(A_, B);
  if (R < ROUND_OFF) return 0;
  double c = (d - dot(k, p) * dot(h, k)) / R;
  if (!cosine(c, slack)) return 0;
  return pair_defer(B, A_, c, A, t, cs);
}

}  // namespace dhk
