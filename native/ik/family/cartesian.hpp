// The cartesian family in axis form: P P P with independent axes.
#pragma once

#include "ik/subproblems.hpp"

namespace dhk {

// P P P: p_t = p_0 + q_1 h_1 + q_2 h_2 + q_3 h_3, a 3 x 3 linear system (Cramer's rule).
inline long cartesian(const Chain& C, const Motion& G, const double*, double* Q) {
  Vec p0 = {C.M[3], C.M[7], C.M[11]};
  Vec d = G(p0) - p0;
  const Vec &a = C.h[0], &b = C.h[1], &c = C.h[2];
  double det = dot(a, cross(b, c));
  if (std::fabs(det) < ROUND_OFF) return 0;
  Q[0] = dot(d, cross(b, c)) / det;
  Q[1] = dot(a, cross(d, c)) / det;
  Q[2] = dot(a, cross(b, d)) / det;
  return 1;
}

}  // namespace dhk
