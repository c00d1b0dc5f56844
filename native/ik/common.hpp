// What the DH-table closed forms share: the candidate table, a model's DH values, the 2R
// rows (Spong Example 3.1).
#pragma once

#include "chain.hpp"
#include "ik/lanes.hpp"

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

}  // namespace dhk
