// The scara family in axis form: R R P R with every axis parallel (Spong Example 3.3).
#pragma once

#include "ik/subproblems.hpp"

namespace dhk {

// R R P R with axes 1, 2, 4 parallel and the prismatic axis 3 along them (SCARA, Spong
// Example 3.3): q_3 from the height of the point of axis 4, a planar 2R problem for q_1, q_2
// (SP3, SP1), q_4 from the remaining angle about the common direction.
inline long scara(const Chain& C, const Motion& G, const double* seed, double* Q) {
  long n = C.n, k = 0;
  const Vec& h = C.h[0];
  double s2 = dot(C.h[1], h) > 0 ? 1.0 : -1.0, s4 = dot(C.h[3], h) > 0 ? 1.0 : -1.0;
  Vec w0 = C.r[3];
  Vec wt = G(w0);
  double q3 = (dot(h, wt - w0)) / dot(h, C.h[2]);
  Vec x0 = w0 + q3 * C.h[2];
  Vec r1w = level(C.r[0], h, wt);
  double t2[2];
  int n2 = sp3(x0 - C.r[1], r1w - C.r[1], C.h[1], norm(perp(wt - C.r[0], h)), t2);
  Vec v = across(h);
  double phi = sp1(v, G.R * v, h, 0.0);
  for (int b = 0; b < n2 && k < MAX_SOLUTIONS; ++b) {
    double* row = Q + n * k;
    Vec x = move(C, 1, t2[b], x0);
    double t1 = sp1(x - C.r[0], wt - C.r[0], h, seed[0]);
    row[0] = t1;
    row[1] = t2[b];
    row[2] = q3;
    row[3] = (phi - t1 - s2 * t2[b]) * s4;
    ++k;
  }
  return k;
}

}  // namespace dhk
