// The cylindrical family in axis form: R P P: Spong's cylindrical arm (Example 3.2).
#pragma once

#include "ik/subproblems.hpp"

namespace dhk {

// R P P with the first prismatic axis along the revolute one and the second across it
// (Spong's cylindrical arm, Example 3.2): q_2 from the height, q_3 from the distance to axis
// 1 (a quadratic), q_1 (SP1). The end frame's origin is placed; its orientation follows q_1.
inline long cylindrical(const Chain& C, const Motion& G, const double* seed, double* Q) {
  long n = C.n, k = 0;
  const Vec &h1 = C.h[0], &r1 = C.r[0];
  Vec p0 = {C.M[3], C.M[7], C.M[11]};
  Vec pt = G(p0);
  double q2 = dot(h1, pt - p0) / dot(h1, C.h[1]);
  Vec a = perp(p0 + q2 * C.h[1] - r1, h1), b = perp(C.h[2], h1);
  double D2 = dot(perp(pt - r1, h1), perp(pt - r1, h1));
  double A = dot(b, b), B = dot(a, b), Cc = dot(a, a) - D2;
  double disc = B * B - A * Cc;
  if (A < SINGULAR_SIN_SQ || disc < -ROUND_OFF) return 0;
  double root = std::sqrt(std::max(0.0, disc));
  for (double q3 : {(-B + root) / A, (-B - root) / A}) {
    if (k == 1 && root == 0.0) break;
    double* row = Q + n * k;
    Vec x = p0 + q2 * C.h[1] + q3 * C.h[2];
    row[0] = sp1(x - r1, pt - r1, h1, seed[0]);
    row[1] = q2;
    row[2] = q3;
    ++k;
  }
  return k;
}

}  // namespace dhk
