// What the DH-table closed forms share: the candidate table, a model's DH values, the
// two-link subproblem (Spong Example 3.1) and the shoulder pair.
#pragma once

#include "chain.hpp"
#include "ik_geometric.hpp"
#include "ik/lanes.hpp"
#include "tolerances.hpp"

namespace dhk {

// A (MAX_SOLUTIONS, n) row-major table of candidates (DH angles, or d for a prismatic joint).
struct Table {
  double* p;
  long n;
  double& operator()(long k, long i) const { return p[k * n + i]; }
};

inline double param(const Model& M, long i, long c) { return M.params[ROW_SIZE * i + c]; }

// The (theta_1, theta_2) rows of two_link from its three angles g: elbow down and up differ
// in the sign of s2 alone, and atan2 is odd in y.
inline void two_link_rows(const double* g, double out[2][2]) {
  out[0][0] = g[0] - g[2];
  out[0][1] = g[1];
  out[1][0] = g[0] + g[2];
  out[1][1] = -g[1];
}

// (cos, sin) of theta_1 = phi + beta and phi + pi - beta, phi the azimuth of (px, py) (r its
// length) and sin beta = off / r: the two shoulder solutions of p . z_1 = off. Per lane.
template <class V>
DHK_INLINE void shoulder_pair(V px, V py, V r, V off, CosSin<V> out[2]) {
  V sb = trig::max_of(trig::splat<V>(-1.0), trig::min_of(trig::splat<V>(1.0), off / r));
  V cb = sqrt_of((1 - sb) * (1 + sb)), cp = px / r, sp = py / r;
  out[0] = {cp * cb - sp * sb, sp * cb + cp * sb};
  out[1] = {-(cp * cb + sp * sb), cp * sb - sp * cb};
}

// The law of cosines of two_link: (c2, s2 >= 0) of the elbow down theta_2; false where
// (x, y) is out of reach.
inline bool elbow(double x, double y, double a1, double a2, double& c2, double& s2) {
  c2 = (x * x + y * y - a1 * a1 - a2 * a2) / (2 * a1 * a2);
  if (!(-1 - ROUND_OFF <= c2 && c2 <= 1 + ROUND_OFF)) return false;
  c2 = std::min(1.0, std::max(-1.0, c2));
  s2 = std::sqrt(1 - c2 * c2);
  return true;
}

// two_link's three atan2 arguments (Y[0..2], X[0..2]: the direction to the point, theta_2
// elbow down, the lean of link 2), the angles' (cos, sin) into cs if given; returns the
// number of solutions (0-2).
inline long two_link_args(double x, double y, double a1, double a2, double* Y, double* X,
                          CS cs[2][2] = nullptr) {
  double c2, s2;
  if (!elbow(x, y, a1, a2, c2, s2)) return 0;
  Y[0] = y; X[0] = x;
  Y[1] = s2; X[1] = c2;
  Y[2] = a2 * s2; X[2] = a1 + a2 * c2;
  if (cs) {                                   // the angles' (cos, sin), from the same sides
    double r = trig::norm2(x, y), u = a1 + a2 * c2, v = a2 * s2, rho = trig::norm2(u, v);
    double cp = r > 0 ? x / r : 1.0, sp = r > 0 ? y / r : 0.0;
    double cl = rho > 0 ? u / rho : 1.0, sl = rho > 0 ? v / rho : 0.0;
    cs[0][0] = {cp * cl + sp * sl, sp * cl - cp * sl};
    cs[0][1] = {c2, s2};
    cs[1][0] = {cp * cl - sp * sl, sp * cl + cp * sl};
    cs[1][1] = {c2, -s2};
  }
  return s2 == 0.0 ? 1 : 2;                   // fully stretched or folded: one solution
}


// (theta_1, theta_2) rows of out (2 x 2) with a1 (c1, s1) + a2 (c12, s12) = (x, y): Spong
// Example 3.1 (law of cosines, elbow down and up). Returns the number of rows (0-2).
inline long two_link(double x, double y, double a1, double a2, double out[2][2]) {
  double Y[3], X[3], g[3];
  long k = two_link_args(x, y, a1, a2, Y, X);
  if (k == 0) return 0;
  trig::atan2_n(Y, X, g, 3);
  two_link_rows(g, out);
  return k;
}

}  // namespace dhk
