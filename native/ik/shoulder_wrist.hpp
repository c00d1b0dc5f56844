// The table form of wrist_1_2_intersecting (and, on the table read from the end, of
// base_wrist_5_6_intersecting): axes 1 and 2 meeting at the shoulder, 4, 5, 6 at the wrist.
#pragma once

#include "ik/spherical_wrist.hpp"

namespace dhk {

// R <- R_z(theta)^T R and R_x(alpha)^T R (3 x 3, row-major; (c, s) of the angle): the
// frame-by-frame product R_3^0^T R_6^0 of shoulder_wrist.
DHK_INLINE void turn_back_z(double c, double s, double* R) {
  for (int j = 0; j < 3; ++j) {
    double r0 = R[j], r1 = R[3 + j];
    R[j] = c * r0 + s * r1;
    R[3 + j] = c * r1 - s * r0;
  }
}
DHK_INLINE void turn_back_x(double c, double s, double* R) {
  for (int j = 0; j < 3; ++j) {
    double r1 = R[3 + j], r2 = R[6 + j];
    R[3 + j] = c * r1 + s * r2;
    R[6 + j] = c * r2 - s * r1;
  }
}

// shoulder_wrist's constants of links 2..4, kept per thread for the last table: v, theta_3's
// equation (K_0, 1 / |(K_c, K_s)|; 0 where the centre or the shoulder point lies on axis 3)
// and the angle of (K_c, K_s) with its (cos, sin).
struct ShoulderLinks {
  double key[9] = {NAN};
  double vx, vy, vz, K0, inv_R, phi, cphi, sphi;
};

inline const ShoulderLinks& shoulder_links(const Model& M) {
  thread_local ShoulderLinks k;
  double key[9] = {param(M, 1, 0), param(M, 1, 1), param(M, 1, 2), param(M, 1, 3),
                   param(M, 2, 0), param(M, 2, 1), param(M, 2, 2), param(M, 2, 3),
                   param(M, 3, 3)};
  if (std::equal(key, key + 9, k.key)) return k;
  std::copy(key, key + 9, k.key);
  double a2 = key[0], c2a = key[1], s2a = key[2], d2 = key[3];
  double a3 = key[4], c3a = key[5], s3a = key[6], d3 = key[7], d4 = key[8];
  k.vx = a3;
  k.vy = -s3a * d4;
  k.vz = d3 + c3a * d4;
  double wx = a2, wy = s2a * d2, wz = c2a * d2;
  double Kc = 2.0 * (wx * k.vx + wy * k.vy), Ks = 2.0 * (wy * k.vx - wx * k.vy);
  k.K0 = a2 * a2 + d2 * d2 + k.vx * k.vx + k.vy * k.vy + k.vz * k.vz + 2.0 * wz * k.vz;
  double R = trig::norm2(Kc, Ks);
  k.inv_R = R < ROUND_OFF ? 0.0 : 1.0 / R;
  k.cphi = R > 0 ? Kc / R : 1.0;
  k.sphi = R > 0 ? Ks / R : 0.0;
  k.phi = trig::atan2(Ks, Kc);
  return k;
}

// Axes 1 and 2 meeting (a_1 = 0, alpha_1 not 0 or 180 deg) and a spherical wrist, any other
// offsets and twists of links 2 and 3 (a Stanford-type arm with a revolute joint 3). With P
// the wrist centre less the shoulder point (0, 0, d_1), P = R_{z,theta1} (R_{x,alpha1}
// R_{z,theta2} q), q = w_0 + R_{x,alpha2} R_{z,theta3} v, w_0 = (a_2, 0, d_2) and v = (a_3,
// -d_4 sin alpha_3, d_3 + d_4 cos alpha_3) (eq. 3.10). |P| = |q| gives K_c c3 + K_s s3 = |P|^2
// - K_0 with w = R_{x,alpha2}^T w_0 (theta_3, both); P's z, sin alpha_1 (s2 q_x + c2 q_y) +
// cos alpha_1 q_z = P_z, gives theta_2 (both); then theta_1 turns (n_x, n_y), n = R_{x,alpha1}
// R_{z,theta2} q, onto (P_x, P_y). The wrist as spherical_wrist's, on R_6^3 = R_3^0^T R_6^0
// formed link by link. Free angles: theta_1 with the centre on axis 1, theta_2 on axis 2.
inline long shoulder_wrist(const Model& M, const double* T, const double* free, Table Th) {
  double d1 = param(M, 0, 3), c1a = param(M, 0, 1), s1a = param(M, 0, 2);
  double a2 = param(M, 1, 0), c2a = param(M, 1, 1), s2a = param(M, 1, 2), d2 = param(M, 1, 3);
  double c3a = param(M, 2, 1), s3a = param(M, 2, 2), d6 = param(M, 5, 3);
  const ShoulderLinks& K = shoulder_links(M);
  double px = T[3] - d6 * T[2], py = T[7] - d6 * T[6], pz = T[11] - d6 * T[10] - d1;
  double vx = K.vx, vy = K.vy, vz = K.vz;
  if (K.inv_R == 0.0) return 0;             // the wrist centre or the shoulder on axis 3
  double c = (px * px + py * py + pz * pz - K.K0) * K.inv_R;
  if (!cosine(c)) return 0;
  Atan2Queue A;
  Lazy t3[2];
  CS c3[2];
  int n3 = pair_about(known(K.phi), K.cphi, K.sphi, c, A, t3, c3);
  bool general = !zyz_wrist(M);
  const DhWrist* gw = general ? &dh_wrist(M) : nullptr;
  struct Arm {
    Lazy t[3];
    long wrist;                                // the ZYZ angles' first slot
  } arms[4];
  ZyzRows zw[4];
  int m = 0;
  double r2 = px * px + py * py, inv_r2 = 1.0 / r2;
  bool on_axis1 = r2 < EPS * EPS, far_from_axis1 = r2 > OFF_AXIS * (r2 + pz * pz);
  for (int b = 0; b < n3; ++b) {
    CS f = c3[b];
    double ux = f.c * vx - f.s * vy, uy = f.s * vx + f.c * vy;
    double qx = a2 + ux, qy = c2a * uy - s2a * vz, qz = d2 + s2a * uy + c2a * vz;
    double e = (pz - c1a * qz) / s1a, rho2 = qx * qx + qy * qy;   // s2 q_x + c2 q_y = e
    Lazy t2[2];
    CS c2[2];
    int n2;
    if (rho2 < EPS * EPS) {                    // the wrist centre on axis 2: theta_2 free
      if (std::fabs(e) > EPS) continue;
      t2[0] = known(free[1]);
      c2[0] = cs_of(free[1]);
      n2 = 1;
    } else {
      double rho = std::sqrt(rho2), c = e / rho;
      if (!cosine(c)) continue;
      n2 = pair_defer_r(qx, qy, rho, c, A, t2, c2);
    }
    for (int a = 0; a < n2; ++a) {
      CS g = c2[a];
      double nx = g.c * qx - g.s * qy, ny = c1a * (g.s * qx + g.c * qy) - s1a * qz;
      Arm& arm = arms[m];
      CS h;
      if (on_axis1) {
        arm.t[0] = known(free[0]);
        h = cs_of(free[0]);
      } else {
        // |(x, y)| = |n_xy| r, |n_xy| = r but for n's rounding (about 1e-16 |q|): 1 / r^2
        // and a Newton step for 1 / |n_xy| (1 / r off by that) unless that rounding is a
        // sizeable part of r (the centre near axis 1, its theta_1 ill-conditioned)
        double y = nx * py - ny * px, x = nx * px + ny * py;
        double inv = far_from_axis1 ? inv_r2 * (1.5 - 0.5 * (nx * nx + ny * ny) * inv_r2)
                                    : 1.0 / trig::norm2(x, y);
        arm.t[0] = lazy(A.add(y, x));
        h = {x * inv, y * inv};
      }
      arm.t[1] = t2[a];
      arm.t[2] = t3[b];
      double R[9] = {T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]};
      turn_back_z(h.c, h.s, R);
      turn_back_x(c1a, s1a, R);
      turn_back_z(g.c, g.s, R);
      turn_back_x(c2a, s2a, R);
      turn_back_z(f.c, f.s, R);
      turn_back_x(c3a, s3a, R);                 // R_6^3
      if (general) {
        dh_general_wrist(*gw, R, free[3], A, zw[m]);
      } else {
        double Y[3], X[3];
        zyz_args(R, Y, X);
        arm.wrist = A.add(Y[0], X[0]);
        A.add(Y[1], X[1]);
        A.add(Y[2], X[2]);
      }
      ++m;
    }
  }
  A.run();
  long k = 0;
  for (int j = 0; j < m; ++j) {
    const Arm& arm = arms[j];
    double t[3] = {arm.t[0].of(A), arm.t[1].of(A), arm.t[2].of(A)};
    k += arm_rows(M, Th, k, t, general ? nullptr : A.ang + arm.wrist, free[3],
                  general ? &zw[j] : nullptr, &A);
  }
  return k;
}

}  // namespace dhk
