// Planar 2R and 3R arms (Spong Example 3.1): the two-link subproblem on the table's a_1, a_2;
// with three links, phi = theta_1 + theta_2 + theta_3 from the end frame's x axis.
#pragma once

#include "ik/common.hpp"

namespace dhk {

inline long planar(const Model& M, const double* T, bool three, Table Th) {
  double a1 = param(M, 0, 0), a2 = param(M, 1, 0);
  double x = T[3], y = T[7];
  double phi = std::atan2(T[4], T[0]);
  if (three) {
    double a3 = param(M, 2, 0);
    x = x - a3 * std::cos(phi);
    y = y - a3 * std::sin(phi);
  }
  double tt[2][2];
  long k = two_link(x, y, a1, a2, tt);
  for (long i = 0; i < k; ++i) {
    Th(i, 0) = tt[i][0];
    Th(i, 1) = tt[i][1];
    if (three) Th(i, 2) = phi - tt[i][0] - tt[i][1];
  }
  return k;
}

}  // namespace dhk
