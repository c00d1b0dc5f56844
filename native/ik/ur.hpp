// The UR family's kernel on the UR table's own pattern (alpha = (90, 0, 0, 90, -90) deg,
// a_4 = d_2 = d_3 = 0; ur_general below serves the family's other tables),
// written once for one target (V = double) and for four (V = trig::V4, the batch).
//
// z_1 = (s1, -c1, 0) is the common direction of the parallel axes 2, 3, 4. The wrist point
// o_5 = o_6 - d_6 z_6 lies at distance d_4 from the arm plane: theta_1, two of them. The
// z_1-row of R_6^1 is (s5 c6, -s5 s6, c5): theta_5 (two, +-) and theta_6 (at the wrist
// singularity s5 = 0, theta_6 is the seed's). T_4^1 = A_1^-1 T_6^0 (A_5 A_6)^-1 leaves a
// planar 2R problem for theta_2, theta_3 and theta_234. Up to 8 candidates; every angle is
// taken at the end, in one atan2_n over all lanes.
#pragma once

#include "chain.hpp"
#include "ik/common.hpp"
#include "ik/lanes.hpp"
#include "tolerances.hpp"

namespace dhk {

// A UR-type arm's 2R inputs for (theta_5, theta_6): T_4^0 = T (A_5 A_6)^-1 gives x_4 and o_4;
// in frame 1's plane (x1, y1; origin o1), (m0, m4) = x_4's (theta_234's cos and sin sides)
// and (PX, PY) = o_4 - a_4 x_4 (the end of link 3; a_4 = 0 on the UR table). T: rows 0-2 of
// the end frame (the lanes' elements).
template <class V>
DHK_INLINE void ur_plane(const Model& M, const V* T, V c5, V s5, V c6, V s6, const double* last,
                         const V* x1, const V* y1, const V* o1, double a4, V& m0, V& m4, V& PX,
                         V& PY) {
  V A5[12], A6[12], W[12];
  dh_matrix_cs(c5, s5, param(M, 4, 3), M.row(4), A5);
  dh_matrix_cs(c6, s6, param(M, 5, 3), last, A6);
  affine_rows(A5, A6, W);                           // A_5 A_6 = T_6^4
  // (T_6^4)^-1 = [R^T, -R^T p]: its x column is R's first row; its origin -R^T p
  V u[3], v[3], w[3];
  for (int i = 0; i < 3; ++i) w[i] = -(W[i] * W[3] + W[4 + i] * W[7] + W[8 + i] * W[11]);
  for (int i = 0; i < 3; ++i) {
    const V* Ti = T + 4 * i;
    u[i] = Ti[0] * W[0] + Ti[1] * W[1] + Ti[2] * W[2];             // x_4 in frame 0
    v[i] = Ti[0] * w[0] + Ti[1] * w[1] + Ti[2] * w[2] + Ti[3] - o1[i];  // o_4 - o_1
  }
  m0 = x1[0] * u[0] + x1[1] * u[1] + x1[2] * u[2];
  m4 = y1[0] * u[0] + y1[1] * u[1] + y1[2] * u[2];
  PX = x1[0] * v[0] + x1[1] * v[1] + x1[2] * v[2] - a4 * m0;
  PY = y1[0] * v[0] + y1[1] * v[1] + y1[2] * v[2] - a4 * m4;
}

// The candidates of the lanes' end frames T[t] (tool and flange removed) into Th[t], their
// numbers into k[t]; theta6_free[t] is theta_6 at the wrist singularity, `last` row 6 of the
// table (its flange folded into the tool, Flange in ik_analytic.hpp).
template <class V>
DHK_INLINE void ur_kernel(const Model& M, const double* const T[], const double* theta6_free,
                          Table* Th, long* k, const double* last) {
  using trig::max_of;
  using trig::min_of;
  using trig::sel;
  using Mask = MaskOf<V>;
  constexpr int L = Lanes<V>::n;
  double a2 = param(M, 1, 0), a3 = param(M, 2, 0), d4 = param(M, 3, 3), d6 = param(M, 5, 3);
  double a1 = param(M, 0, 0), ca1 = param(M, 0, 1), sa1 = param(M, 0, 2), d1 = param(M, 0, 3);
  V one = trig::splat<V>(1.0), zero = trig::splat<V>(0.0), minus_one = trig::splat<V>(-1.0);
  V Te[12];
  for (int e = 0; e < 12; ++e) Te[e] = element<V>(T, e);
  V px = Te[3] - d6 * Te[2], py = Te[7] - d6 * Te[6];
  V r = norm2_of(px, py);
  Mask out = (r < std::fabs(d4) - ROUND_OFF) | (r < EPS);   // the wrist point out of reach
  CosSin<V> t1[2];
  shoulder_pair(px, py, r, trig::splat<V>(d4), t1);
  // atan2 arguments (Y, X): theta_1 (0, 1), theta_5 (2, 3), theta_6 (4, 5) of each theta_1;
  // per branch j = 2 theta_1 + wrist, at 6 + 4 j: theta_234, the 2R problem's azimuth, its
  // theta_3 and its lean (two_link's); unused slots (1, 1), any in-domain pair
  V Y[24], X[24];
  double ang[24 * L];
  for (int j = 0; j < 24; ++j) Y[j] = X[j] = one;
  Mask singular[2], rows[4][2];                              // rows[j][i]: 2R row i
  for (int j = 0; j < 4; ++j) rows[j][0] = rows[j][1] = zero != zero;
  for (int a = 0; a < 2; ++a) {
    V c1 = t1[a].c, s1 = t1[a].s;
    Y[a] = sel(out, one, s1);
    X[a] = sel(out, one, c1);
    V c5 = Te[2] * s1 - Te[6] * c1;                          // z_6 . z_1 = c5
    Mask go = not_of(out) & not_of(trig::abs_of(c5) > 1 + ROUND_OFF);
    c5 = max_of(minus_one, min_of(one, c5));
    V xz1 = Te[0] * s1 - Te[4] * c1, yz1 = Te[1] * s1 - Te[5] * c1;   // s5 c6, -s5 s6
    // theta_5 in [0, pi]: its sine from those two, not sqrt(1 - c5^2), whose rounding near
    // c5 = 1 would move theta_5 by 1e-8
    V s5 = norm2_of(xz1, yz1);
    Y[2 + a] = sel(go, s5, one);
    X[2 + a] = sel(go, c5, one);
    singular[a] = s5 < SINGULAR_SIN;
    V h = norm2_of(xz1, yz1);
    CosSin<V> c6 = {xz1 / h, -yz1 / h};
    Mask turn = go & not_of(singular[a]);
    Y[4 + a] = sel(turn, -yz1, one);
    X[4 + a] = sel(turn, xz1, one);
    for (int t = 0; t < L; ++t) {
      if (!lane(singular[a], t)) continue;
      double fs, fc;
      trig::sincos(theta6_free[t], fs, fc);
      at(c6.c, t) = fc;
      at(c6.s, t) = fs;
    }
    // rows 0, 1 of A_1^-1 = R_1^T (x - o_1): x_1 and y_1 of frame 1, its origin o_1
    V x1[3] = {c1, s1, zero}, y1[3] = {-s1 * ca1, c1 * ca1, trig::splat<V>(sa1)};
    V o1[3] = {a1 * c1, a1 * s1, trig::splat<V>(d1)};
    for (int b = 0; b < 2; ++b) {
      Mask on = b == 1 ? go & (c5 != 1.0) : go;              // wrist singular: one theta_5
      // theta_6 of -theta_5 turns by pi
      Mask flip = b == 1 ? not_of(singular[a]) : zero != zero;
      int j = 2 * a + b;
      CosSin<V> c6b = {sel(flip, -c6.c, c6.c), sel(flip, -c6.s, c6.s)};
      V m0, m4, PX, PY;
      ur_plane(M, Te, c5, b == 0 ? s5 : -s5, c6b.c, c6b.s, last, x1, y1, o1, 0.0, m0, m4, PX,
               PY);
      V* yj = Y + 6 + 4 * j;
      V* xj = X + 6 + 4 * j;
      yj[0] = sel(on, m4, one);
      xj[0] = sel(on, m0, one);
      // the 2R problem (Spong Example 3.1): the law of cosines, then the three angles' sides
      V c2 = (PX * PX + PY * PY - a2 * a2 - a3 * a3) / (2 * a2 * a3);
      Mask reach = on & (-1 - ROUND_OFF <= c2) & (c2 <= 1 + ROUND_OFF);
      c2 = min_of(one, max_of(minus_one, c2));
      V s2 = sqrt_of(1 - c2 * c2);
      yj[1] = sel(reach, PY, one);
      xj[1] = sel(reach, PX, one);
      yj[2] = sel(reach, s2, one);
      xj[2] = sel(reach, c2, one);
      yj[3] = sel(reach, a3 * s2, one);
      xj[3] = sel(reach, a2 + a3 * c2, one);
      rows[j][0] = reach;
      rows[j][1] = reach & (s2 != 0.0);                       // stretched or folded: one
    }
  }
  trig::atan2_n(reinterpret_cast<const double*>(Y), reinterpret_cast<const double*>(X), ang,
                24 * L);
  for (int t = 0; t < L; ++t) {
    Table& Tt = Th[t];
    long kt = 0;
    for (int j = 0; j < 4; ++j) {
      if (!lane(rows[j][0], t)) continue;
      int a = j / 2, b = j % 2;
      bool sing = lane(singular[a], t), flip = b == 1 && !sing;
      double t1a = ang[L * a + t], t5 = b == 0 ? ang[L * (2 + a) + t] : -ang[L * (2 + a) + t];
      double t6 = sing ? theta6_free[t] : ang[L * (4 + a) + t];
      if (flip) t6 += M_PI;
      double g[4] = {ang[L * (6 + 4 * j) + t], ang[L * (7 + 4 * j) + t],
                     ang[L * (8 + 4 * j) + t], ang[L * (9 + 4 * j) + t]}, tt[2][2];
      two_link_rows(g + 1, tt);
      for (int i = 0; i < 2; ++i) {
        if (!lane(rows[j][i], t)) continue;
        Tt(kt, 0) = t1a; Tt(kt, 1) = tt[i][0]; Tt(kt, 2) = tt[i][1];
        Tt(kt, 3) = g[0] - tt[i][0] - tt[i][1]; Tt(kt, 4) = t5; Tt(kt, 5) = t6;
        kt += 1;
      }
    }
    k[t] = kt;
  }
}

// One target's UR candidates into Th; returns their number.
inline long ur(const Model& M, const double* T, double theta6_free, Table Th,
               const double* last) {
  const double* ends[1] = {T};
  long k;
  ur_kernel<double>(M, ends, &theta6_free, &Th, &k, last);
  return k;
}

// Four targets' (the batch, lanes4::best_solutions).
DHK_CLONES inline void ur_lanes(const Model& M, const double* const T[4],
                                const double* theta6_free, Table* Th, long* k,
                                const double* last) {
  ur_kernel<trig::V4>(M, T, theta6_free, Th, k, last);
}

// ur() for the other arms with axes 2, 3, 4 parallel and axes 5 and 6 meeting (a_5 = 0):
// twists alpha_1, alpha_4, alpha_5 of any angle, offsets a_4, d_2, d_3. The wrist point o_5
// is D = d_2 + d_3 + d_4 + d_5 cos alpha_4 from the arm plane through o_1, normal z_1 =
// (s1 sin alpha_1, -c1 sin alpha_1, cos alpha_1) (theta_1). z_1 . z_6 = cos
// alpha_4 cos alpha_5 - sin alpha_4 sin alpha_5 cos theta_5 (theta_5, both signs); z_1 in
// frame 6 is R_z(-theta_6) w, w = R_x(-alpha_5) R_z(-theta_5) R_x(-alpha_4) z (theta_6, for
// each theta_5); the end of link 3 is o_4 - a_4 x_4 (- d_4 z_3, out of the plane).
inline long ur_general(const Model& M, const double* T, double theta6_free, Table Th,
                       const double* last) {
  double a2 = param(M, 1, 0), a3 = param(M, 2, 0), a4 = param(M, 3, 0), d6 = param(M, 5, 3);
  double a1 = param(M, 0, 0), ca1 = param(M, 0, 1), sa1 = param(M, 0, 2), d1 = param(M, 0, 3);
  double c4a = param(M, 3, 1), s4a = param(M, 3, 2), c5a = param(M, 4, 1), s5a = param(M, 4, 2);
  double D = param(M, 1, 3) + param(M, 2, 3) + param(M, 3, 3) + param(M, 4, 3) * c4a;
  double cos_p = c4a * c5a - s4a * s5a, cos_m = c4a * c5a + s4a * s5a;   // cos(a4 +- a5)
  double px = T[3] - d6 * T[2], py = T[7] - d6 * T[6], pz = T[11] - d6 * T[10];
  double off = (D - ca1 * (pz - d1)) / sa1;             // s1 px - c1 py
  double r = trig::norm2(px, py);
  if (r < std::fabs(off) - ROUND_OFF || r < EPS) return 0;
  CosSin<double> t1cs[2];
  shoulder_pair(px, py, r, off, t1cs);
  // atan2 arguments: theta_1 (0, 1); per branch j = 2 theta_1 + sign of theta_5, at 2 + 6 j:
  // theta_5, theta_6, theta_234, then two_link's three
  double Y[28], X[28], ang[28];
  std::fill(Y, Y + 28, 1.0);
  std::fill(X, X + 28, 1.0);
  long rows[4] = {0, 0, 0, 0};
  bool free6[4] = {false, false, false, false};
  for (int a = 0; a < 2; ++a) {
    double c1 = t1cs[a].c, s1 = t1cs[a].s;
    Y[a] = s1; X[a] = c1;
    double z1[3] = {s1 * sa1, -c1 * sa1, ca1};          // z_6 . z_1, x_6 . z_1, y_6 . z_1
    double zz = T[2] * z1[0] + T[6] * z1[1] + T[10] * z1[2];
    double xz = T[0] * z1[0] + T[4] * z1[1] + T[8] * z1[2];
    double yz = T[1] * z1[0] + T[5] * z1[1] + T[9] * z1[2];
    double c5 = (c4a * c5a - zz) / (s4a * s5a);
    if (std::fabs(c5) > 1 + ROUND_OFF) continue;
    c5 = std::max(-1.0, std::min(1.0, c5));
    // sin theta_5 from (1 -+ c5) (s4a s5a)^2 = (cos(a4 + a5) - zz)(zz - cos(a4 - a5)), each
    // factor as (1 -+ cos) -+ (1 -+ zz) with the small ones, 1 -+ zz = (xz^2 + yz^2) / (1 +-
    // zz): its digits kept where axis 6 comes along +-z_1
    double su2 = xz * xz + yz * yz, big = zz > 0.0 ? 1.0 + zz : 1.0 - zz, small = su2 / big;
    double om = zz > 0.0 ? small : big, op = zz > 0.0 ? big : small;     // 1 - zz, 1 + zz
    double f1 = cos_p > 0.0 ? (cos_p - 1.0) + om : (1.0 + cos_p) - op;
    double f2 = cos_m > 0.0 ? (1.0 - cos_m) - om : op - (1.0 + cos_m);
    double s5 = std::sqrt(std::max(0.0, f1 * f2)) / std::fabs(s4a * s5a);
    double x1[3] = {c1, s1, 0.0}, y1[3] = {-s1 * ca1, c1 * ca1, sa1};
    double o1[3] = {a1 * c1, a1 * s1, d1};
    for (int b = 0; b < 2; ++b) {
      if (b == 1 && s5 == 0.0) break;                   // one theta_5
      int j = 2 * a + b;
      double sb = b == 0 ? s5 : -s5, *y = Y + 2 + 6 * j, *x = X + 2 + 6 * j;
      y[0] = sb; x[0] = c5;
      double wx = s4a * sb, wy = c5a * s4a * c5 + s5a * c4a, hw = trig::norm2(wx, wy);
      CS c6;
      free6[j] = hw < SINGULAR_SIN;                            // z_1 along z_6: theta_6 free
      if (free6[j]) {
        trig::sincos(theta6_free, c6.s, c6.c);
      } else {
        double cy = wy * xz - wx * yz, cx = wx * xz + wy * yz, h = trig::norm2(cx, cy);
        y[1] = cy; x[1] = cx;
        c6 = {cx / h, cy / h};
      }
      double m0, m4, PX, PY;
      ur_plane(M, T, c5, sb, c6.c, c6.s, last, x1, y1, o1, a4, m0, m4, PX, PY);
      y[2] = m4; x[2] = m0;
      rows[j] = two_link_args(PX, PY, a2, a3, y + 3, x + 3);
    }
  }
  trig::atan2_n(Y, X, ang, 28);
  long k = 0;
  for (int j = 0; j < 4; ++j) {
    const double* g = ang + 2 + 6 * j;                // theta_5, theta_6, theta_234, two_link's
    double tt[2][2];
    if (rows[j] == 0) continue;
    two_link_rows(g + 3, tt);
    for (long i = 0; i < rows[j]; ++i) {
      Th(k, 0) = ang[j / 2]; Th(k, 1) = tt[i][0]; Th(k, 2) = tt[i][1];
      Th(k, 3) = g[2] - tt[i][0] - tt[i][1]; Th(k, 4) = g[0];
      Th(k, 5) = free6[j] ? theta6_free : g[1];
      k += 1;
    }
  }
  return k;
}

// Whether a UR-family table has the UR table's own twists and offsets (ur(); the others of
// the family take ur_general()).
inline bool ur_exact(const Model& M) {
  return param(M, 0, 1) == 0.0 && param(M, 0, 2) == 1.0 && param(M, 3, 1) == 0.0 &&
         param(M, 3, 2) == 1.0 && param(M, 4, 1) == 0.0 && param(M, 4, 2) == -1.0 &&
         param(M, 3, 0) == 0.0 && param(M, 1, 3) == 0.0 && param(M, 2, 3) == 0.0;
}

}  // namespace dhk
