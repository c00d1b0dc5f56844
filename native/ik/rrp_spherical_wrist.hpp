// The Stanford-type arm (R R P with a spherical wrist; Spong Example 3.5, sec. 3.3.2).
#pragma once

#include "ik/spherical_wrist.hpp"

namespace dhk {

// Stanford-type arm (R R P, a_1..3 = 0, alpha_1, alpha_2 = +-90, alpha_3 = 0). With sigma_i =
// sin alpha_i, z_1 = (sigma_1 s1, -sigma_1 c1, 0) and z_2 = (sigma_2 s2 c1, sigma_2 s2 s1,
// -sigma_1 sigma_2 c2), the wrist centre is o_c = o_1 + d_2 z_1 + D z_2 with D = d_3 + d_4
// (Spong sec. 3.3.2, spherical configuration). In frame 0 its (x, y) is R_{z,theta1} (u,
// -sigma_1 d_2) with u = sigma_2 D s2 = +-sqrt(r^2 - d_2^2), giving theta_1; D c2 = -sigma_1
// sigma_2 (z_c - d_1) and D = +-|(u, D c2)| give theta_2 and d_3. Up to 4 arm solutions x 2
// wrist branches.
inline long rrp_spherical_wrist(const Model& M, const double* T, double theta4_free, Table Th) {
  double d1 = param(M, 0, 3), d2 = param(M, 1, 3), d4 = param(M, 3, 3), d6 = param(M, 5, 3);
  double s1a = param(M, 0, 2), s2a = param(M, 1, 2);
  double px = T[3] - d6 * T[2], py = T[7] - d6 * T[6], pz = T[11] - d6 * T[10];
  double r2 = px * px + py * py;
  if (r2 < d2 * d2 - ROUND_OFF) return 0;
  double u0 = std::sqrt(std::max(0.0, r2 - d2 * d2));
  double v = -s1a * s2a * (pz - d1);                       // D c2
  double phi = std::atan2(py, px);
  double R[16];
  long k = 0;
  for (int b = 0; b < 2; ++b) {
    if (b == 1 && u0 == 0.0) break;                         // o_c over the z_0 axis
    double u = b == 0 ? u0 : -u0;
    double t1 = phi - std::atan2(-s1a * d2, u);
    double D0 = trig::norm2(u, v);
    if (D0 < EPS) continue;
    for (double D : {D0, -D0}) {
      double t2 = std::atan2(s2a * u / D, v / D);
      Th(k, 0) = t1; Th(k, 1) = t2; Th(k, 2) = D - d4;
      Th(k + 1, 0) = t1; Th(k + 1, 1) = t2; Th(k + 1, 2) = D - d4;
      T03(M, Th, k, R);
      wrist(M, T, m4(R), theta4_free, Th, k);
      k += 2;
    }
  }
  return k;
}

}  // namespace dhk
