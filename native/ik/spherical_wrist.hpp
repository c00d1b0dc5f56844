// The spherical-wrist family (PUMA, KUKA, ABB, Fanuc: R R R with alpha_2 = 0, a_2 != 0, axes
// 4, 5, 6 meeting; Spong sec. 3.3): the arm from the wrist centre, the wrist from R_6^3 as
// ZYZ angles (eq. 2.27-2.38) or, for other twists, the geometric kernels' general wrist.
#pragma once

#include "ik_geometric.hpp"
#include "ik/common.hpp"
#include "ik/lanes.hpp"
#include "tolerances.hpp"

namespace dhk {

// (the DH-table kernels' wrist rows, until they go)
struct ZyzRows {
  Lazy a[2], b[2], c[2];
  int m;
};

inline void general_wrist_defer(const Chain& C, const double* L, double free_a, Atan2Queue& A,
                                ZyzRows& z) {
  const Chain::GeneralWrist& g = C.gw;
  double ux = L[2], uy = L[5], uz = L[8], su2 = ux * ux + uy * uy;
  bool up = uz > 0.0;
  double big = up ? 1.0 + uz : 1.0 - uz, small = su2 / big;    // 1 +- u_z and 1 -+ u_z
  double f1 = g.e1 + (up ? small : big), f2 = g.e2 + (up ? big : small), tol = EPS * g.rho;
  z.m = 0;
  if (f1 < -tol || f2 < -tol) return;                   // out of the wrist's reach
  double sb = std::sqrt(std::max(0.0, f1) * std::max(0.0, f2)), cb = uz - g.C0;
  double sbeta = sb * g.inv_rho, cbeta = cb * g.inv_rho;
  long b = A.add(sb, cb);
  z.m = sb > 0.0 ? 2 : 1;
  for (int j = 0; j < z.m; ++j) {
    double sg = j == 0 ? 1.0 : -1.0;                    // q_b = phi + sg beta
    double c = g.cphi * cbeta - sg * g.sphi * sbeta, s = g.sphi * cbeta + sg * g.cphi * sbeta;
    double px = g.P[0][0] + c * g.P[1][0] + s * g.P[2][0];
    double py = g.P[0][1] + c * g.P[1][1] + s * g.P[2][1];
    // (x, y) = r (cos q_a, sin q_a): w = r R_a^T (W x_c in B_l), whose direction q_c reads
    double y = px * uy - py * ux, x = px * ux + py * uy, r;
    if (su2 < ROUND_OFF_SQ || px * px + py * py < ROUND_OFF_SQ) {
      z.a[j] = known(free_a);
      CS a = cs_of(free_a);
      x = a.c;
      y = a.s;
      r = 1.0;
    } else {
      z.a[j] = lazy(A.add(y, x));
      r = std::sqrt(x * x + y * y);
    }
    z.b[j] = lazy(b, -1, sg, 1.0, g.phi);
    double w[3] = {x * L[0] + y * L[3], x * L[3] - y * L[0], r * L[6]};
    double t[2];
    for (int i = 0; i < 2; ++i) {
      const double *k0 = g.K[0][i], *k1 = g.K[1][i], *k2 = g.K[2][i];
      t[i] = (k0[0] * w[0] + k0[1] * w[1] + k0[2] * w[2]) +
             c * (k1[0] * w[0] + k1[1] * w[1] + k1[2] * w[2]) -
             s * (k2[0] * w[0] + k2[1] * w[1] + k2[2] * w[2]);
    }
    z.c[j] = lazy(A.add(t[1], t[0]));
  }
}


// The three atan2 arguments (Y, X) of the ZYZ angles (eq. 2.29-2.38) of R_6^3 = R_3^0^T
// R_6^0 (phi = 0 where |(r13, r23)| < ZYZ_SINGULAR), as euler_zyz_from_matrix forms them.
inline void zyz_args(const double* R, double* Y, double* X) {
  double r13 = R[2], r23 = R[5], h = trig::norm2(r13, r23);
  bool singular = h < ZYZ_SINGULAR;
  double cf = singular ? 1.0 : r13 / h, sf = singular ? 0.0 : r23 / h;
  Y[0] = singular ? 0.0 : r23; X[0] = singular ? 1.0 : r13;
  Y[1] = std::fabs(cf * r13 + sf * r23); X[1] = R[8];
  Y[2] = cf * R[3] - sf * R[0]; X[2] = cf * R[4] - sf * R[1];
}

// P^T B of 3 x 3 blocks (P's rows sp apart, B's sb apart: 3 for a rotation, 4 for a
// transform's) into out (3 x 3).
inline void transpose_product(const double* P, long sp, const double* B, long sb, double* out) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      out[3 * r + c] = P[r] * B[c] + P[sp + r] * B[sb + c] + P[2 * sp + r] * B[2 * sb + c];
}

inline void wrist_args(const double* T, CMat R03, double* Y, double* X) {
  double R[9];
  transpose_product(R03.p, R03.s, T, 4, R);                   // R_6^3 = R_3^0^T R_6^0
  zyz_args(R, Y, X);
}

// Rows k, k + 1 of Th: theta_4..6 from the ZYZ angles g of R_6^3 = R_{z,theta4}
// R_{y,-s theta5} R_{z,theta6} (s = sin alpha_4); both branches (theta_5, theta_4 + pi,
// theta_6 + pi). At the wrist singularity theta_4 = theta4_free.
inline void wrist_rows(const Model& M, const double* g, double theta4_free, Table Th, long k) {
  double f = g[0], th = g[1], p = g[2];
  if (th < SINGULAR_SIN) {
    p = p + f - theta4_free;
    f = theta4_free;
  }
  double s4a = param(M, 3, 2);
  Th(k, 3) = f; Th(k, 4) = -s4a * th; Th(k, 5) = p;
  Th(k + 1, 3) = f + M_PI; Th(k + 1, 4) = s4a * th; Th(k + 1, 5) = p + M_PI;
}

// Rows k.. of Th for one arm solution (theta_1..3 in t) with its wrist: the ZYZ angles g
// (wrist_rows: both branches) where z is null, else the general wrist's rows z on queue A.
// Returns their number.
DHK_INLINE long arm_rows(const Model& M, Table Th, long k, const double* t, const double* g,
                         double theta4_free, const ZyzRows* z, const Atan2Queue* A) {
  int rows = z ? z->m : 2;
  for (int r = 0; r < rows; ++r)
    for (int i = 0; i < 3; ++i) Th(k + r, i) = t[i];
  if (!z) {
    wrist_rows(M, g, theta4_free, Th, k);
    return 2;
  }
  for (int r = 0; r < rows; ++r) {
    Th(k + r, 3) = z->a[r].of(*A); Th(k + r, 4) = z->b[r].of(*A); Th(k + r, 5) = z->c[r].of(*A);
  }
  return rows;
}

inline void wrist(const Model& M, const double* T, CMat R03, double theta4_free, Table Th,
                  long k) {
  double Y[3], X[3], g[3];
  wrist_args(T, R03, Y, X);
  trig::atan2_n(Y, X, g, 3);
  wrist_rows(M, g, theta4_free, Th, k);
}

// T_3^0 (into out) of the arm angles in row k of Th (joint 3 prismatic or revolute).
inline void T03(const Model& M, Table Th, long k, double* out) {
  double A[16], B[16], C[16], q[3];
  for (long i = 0; i < 3; ++i)
    q[i] = Th(k, i) - (M.prismatic(i) ? param(M, i, 3) : param(M, i, 4));
  dh_matrix(q[0], M.row(0), false, A);
  dh_matrix(q[1], M.row(1), false, B);
  affine_product(A, B, C);
  dh_matrix(q[2], M.row(2), false, A);
  affine_product(C, A, out);
}

// Whether a spherical wrist's twists are the ZYZ pattern (alpha_4 = +-90 deg, alpha_5 =
// -alpha_4), held exactly by the model (Robot rounds twists within 1e-12 of 90 deg).
inline bool zyz_wrist(const Model& M) {
  return param(M, 3, 1) == 0.0 && param(M, 4, 1) == 0.0 && param(M, 4, 2) == -param(M, 3, 2);
}

// A spherical wrist whose twists are not the ZYZ pattern (alpha_4 = +-90 deg, alpha_5 =
// -alpha_4): in frame 3, R_6^3 = R_z(theta4) R_x(alpha4) R_z(theta5) R_x(alpha5) R_z(theta6)
// = rot(h_a, theta4) rot(h_b, theta5) rot(h_c, theta6) R_x(alpha4 + alpha5) with h_a = z,
// h_b = R_x(alpha4) z, h_c = R_x(alpha4) R_x(alpha5) z: the geometric kernels' general wrist
// (general_wrist_defer) on those axes, its constants kept per thread for the last twists.
// From R_6^3, its L = B_l^T W B_r has column 3 B_l^T R_6^3 z and column 1 B_l^T R_6^3 x_r,
// x_r = R_x(alpha4 + alpha5)^T x_c.
struct DhWrist {
  double key[4] = {NAN, NAN, NAN, NAN};                 // cos, sin of alpha_4, alpha_5
  Chain axes;
  Vec x_r;
  double c45, inv_s45;                                  // cos a4 cos a5, 1 / (sin a4 sin a5)
  bool mirrored;                                        // alpha_5 = -alpha_4 exactly
};

inline const DhWrist& dh_wrist(const Model& M) {
  thread_local DhWrist w;
  double c4 = param(M, 3, 1), s4 = param(M, 3, 2), c5 = param(M, 4, 1), s5 = param(M, 4, 2);
  if (w.key[0] == c4 && w.key[1] == s4 && w.key[2] == c5 && w.key[3] == s5) return w;
  Chain& C = w.axes;
  C.n = 6;
  for (int i = 3; i < 6; ++i) C.prismatic[i] = false;
  C.h[3] = {0.0, 0.0, 1.0};
  C.h[4] = {0.0, -s4, c4};
  C.h[5] = {0.0, -(c4 * s5 + s4 * c5), c4 * c5 - s4 * s5};
  prepare_general_wrist(C);
  const Vec& x = C.wb[0];                                 // R_x(-alpha5) R_x(-alpha4) x
  Vec y = {x[0], c4 * x[1] + s4 * x[2], -s4 * x[1] + c4 * x[2]};
  w.x_r = {y[0], c5 * y[1] + s5 * y[2], -s5 * y[1] + c5 * y[2]};
  w.c45 = c4 * c5;
  w.inv_s45 = 1.0 / (s4 * s5);
  w.mirrored = c5 == c4 && s5 == -s4;
  w.key[0] = c4; w.key[1] = s4; w.key[2] = c5; w.key[3] = s5;
  return w;
}

// The general wrist away from its singular directions (|(r13, r23)|^2 > 0.1): from R_6^3's
// third column and row alone, as Spong's ZYZ angles (eq. 2.27-2.38) are. R_6^3 e_3 =
// R_z(theta4) a and e_3^T R_6^3 = b^T R_z(theta6) with a = R_x(a4) R_z(theta5) R_x(a5) e_3 =
// (s5 S, -c4 s5 C - s4 c5, c4 c5 - s4 s5 C) and b = (s4 S, s4 c5 C + c4 s5, a_z) (C, S: cos,
// sin theta5), so r33 gives C (both signs of S), and theta4 = atan2(r23, r13) - atan2(a_y,
// a_x), theta6 = atan2(b_y, b_x) - atan2(r32, r31); S -> -S mirrors a_x and b_x, so both
// solutions take the same five atan2s. With alpha_5 = -alpha_4, b = (-a_x, a_y): four, since
// atan2(b_y, b_x) = pi - atan2(a_y, a_x). False where the wrist is near singular, for
// general_wrist_defer, whose theta6 takes up theta4's error there.
// (far_wrist_rows: its rows from the five (mirrored: four) slots from t5 on: theta5, then
// theta4's two and theta6's two (one) angles.)
inline int far_wrist_slots(bool mirrored) { return mirrored ? 4 : 5; }
inline void far_wrist_rows(long t5, double S, bool mirrored, ZyzRows& z) {
  long p4 = t5 + 1, x4 = t5 + 2, p6 = t5 + 3, x6 = t5 + 4;
  z.a[0] = lazy(p4, x4, 1.0, -1.0);                    // S > 0
  z.b[0] = lazy(t5);
  z.a[1] = lazy(p4, x4, 1.0, 1.0, -M_PI);              // -S: atan2(y, -x) = pi - atan2(y, x)
  z.b[1] = lazy(t5, -1, -1.0);
  if (mirrored) {                                      // atan2(b_y, b_x) = pi - x4
    z.c[0] = lazy(x4, p6, -1.0, -1.0, M_PI);
    z.c[1] = lazy(x4, p6, 1.0, -1.0);
  } else {
    z.c[0] = lazy(x6, p6, 1.0, -1.0);
    z.c[1] = lazy(x6, p6, -1.0, -1.0, M_PI);
  }
  z.m = S > 0.0 ? 2 : 1;
}

inline bool dh_general_wrist_far(const DhWrist& w, const double* R, Atan2Queue& A,
                                 ZyzRows& z) {
  double su2 = R[2] * R[2] + R[5] * R[5];
  if (!(su2 > FAR_WRIST)) return false;
  double c4 = w.key[0], s4 = w.key[1], c5 = w.key[2], s5 = w.key[3];
  double C = (w.c45 - R[8]) * w.inv_s45;
  z.m = 0;
  if (!cosine(C)) return true;                          // out of the wrist's reach
  double S = std::sqrt((1.0 - C) * (1.0 + C));
  long t5 = A.add(S, C);
  A.add(R[5], R[2]);
  A.add(-c4 * s5 * C - s4 * c5, s5 * S);
  A.add(R[7], R[6]);
  if (!w.mirrored) A.add(s4 * c5 * C + c4 * s5, s4 * S);
  far_wrist_rows(t5, S, w.mirrored, z);
  return true;
}

// general_wrist_defer's L of R_6^3 (3 x 3, full).
inline void dh_wrist_matrix(const DhWrist& w, const double* R, double* L) {
  const Vec* l = w.axes.wl;
  double z[3] = {R[2], R[5], R[8]}, x[3];
  for (int r = 0; r < 3; ++r) x[r] = R[3 * r] * w.x_r[0] + R[3 * r + 1] * w.x_r[1] +
                                     R[3 * r + 2] * w.x_r[2];
  for (int i = 0; i < 3; ++i) {
    L[3 * i + 2] = l[i][0] * z[0] + l[i][1] * z[1] + l[i][2] * z[2];
    L[3 * i] = l[i][0] * x[0] + l[i][1] * x[1] + l[i][2] * x[2];
    L[3 * i + 1] = NAN;
  }
}

// The general wrist of R_6^3: dh_general_wrist_far, else (near its singular directions)
// general_wrist_defer.
DHK_INLINE void dh_general_wrist(const DhWrist& w, const double* R, double free_a,
                                 Atan2Queue& A, ZyzRows& z) {
  if (dh_general_wrist_far(w, R, A, z)) return;
  double L[9];
  dh_wrist_matrix(w, R, L);
  general_wrist_defer(w.axes, L, free_a, A, z);
}

// PUMA- and industrial-type arm: wrist centre -> theta_1, then a 2R problem in frame 1. The
// wrist centre p (relative to o_0 + d_1 z_0) has p . z_1 = d_2 + d_3 (the lateral offset,
// which o_1 does not change), giving theta_1; in frame 1, whose origin is a_1 along x_1 (the
// shoulder offset of KUKA / ABB / Fanuc arms), X = p . x_1 - a_1 and Y = p . y_1 are reached by
// links a_2 and |(a_3, d_4)|; R_6^3 gives the wrist.
//
// spherical_wrist's candidates of the lanes' end frames T[t] (tool and flange removed) into
// Th[t], their numbers into k[t]; theta1_free[t], theta4_free[t]: theta_1 with the wrist
// centre on axis 1, theta_4 at the wrist singularity. Written once for one target (V = double)
// and four (V = trig::V4, the batch). The general wrist (not ZYZ): away from its singular
// directions in closed form with the lanes (dh_general_wrist_far), near them (rare)
// general_wrist_defer on the lane alone.
template <class V>
DHK_INLINE void spherical_wrist_kernel(const Model& M, const double* const T[],
                                       const double* theta1_free, const double* theta4_free,
                                       Table* Th, long* k) {
  using trig::abs_of;
  using trig::max_of;
  using trig::min_of;
  using trig::sel;
  using Mask = MaskOf<V>;
  constexpr int L = Lanes<V>::n;
  bool general = !zyz_wrist(M);
  const DhWrist* gw = general ? &dh_wrist(M) : nullptr;
  int per = general ? far_wrist_slots(gw->mirrored) : 0, wrist_slots = 4 * per;
  double a1 = param(M, 0, 0), d1 = param(M, 0, 3), a2 = param(M, 1, 0), a3 = param(M, 2, 0);
  double d4 = param(M, 3, 3), d6 = param(M, 5, 3);
  double c1a = param(M, 0, 1), s1a = param(M, 0, 2), c3a = param(M, 2, 1), s3a = param(M, 2, 2);
  V px = element<V>(T, 3) - d6 * element<V>(T, 2), py = element<V>(T, 7) - d6 * element<V>(T, 6);
  V pz = element<V>(T, 11) - d6 * element<V>(T, 10) - d1;
  V off = (trig::splat<V>(param(M, 1, 3) + param(M, 2, 3) + d4 * c3a) - c1a * pz) / s1a;
  V r = norm2_of(px, py);
  Mask out = r < abs_of(off) - ROUND_OFF;                       // spherical_wrist's first return 0
  Mask free1 = r < EPS;
  out = out | (free1 & (abs_of(off) > EPS));
  CosSin<V> t1[2];
  {
    shoulder_pair(px, py, r, off, t1);
    for (int t = 0; t < L; ++t) {
      if (!lane(free1, t)) continue;
      double fs, fc;
      trig::sincos(theta1_free[t], fs, fc);
      for (int a = 0; a < 2; ++a) {
        at(t1[a].c, t) = fc;
        at(t1[a].s, t) = fs;
      }
    }
  }
  double Lk = trig::norm2(a3, s3a * d4);
  CS b{a3 / Lk, s3a * d4 / Lk};
  thread_local double beta_y = NAN, beta_x = NAN, beta = 0.0;    // as spherical_wrist's
  if (s3a * d4 != beta_y || a3 != beta_x) {
    beta_y = s3a * d4;
    beta_x = a3;
    beta = trig::atan2(beta_y, beta_x);
  }
  // spherical_wrist's 20 atan2 slots, each four lanes (unused: 1.0, any in-domain pair); with
  // the general wrist its 8 arm slots and then five (or four) per arm solution
  // (dh_general_wrist_far)
  V Y[28], X[28];
  double ang[28 * L];
  for (int j = 0; j < 28; ++j) Y[j] = X[j] = trig::splat<V>(1.0);
  Mask far[4], reach_w[4];                                   // per arm solution 2 a + i
  V S_w[4], R_w[4][9];
  V one = trig::splat<V>(1.0), zero = trig::splat<V>(0.0);
  Mask rows[2][2];                                           // arm solution i of theta_1 a
  for (int a = 0; a < 2; ++a) {
    CosSin<V> c1 = t1[a];
    Y[a] = sel(out, one, c1.s); X[a] = sel(out, one, c1.c);     // (out: never read)
    V PX = px * c1.c + py * c1.s - a1;
    V PY = c1a * (py * c1.c - px * c1.s) + s1a * pz;
    // two_link_args(PX, PY, a2, L): elbow's law of cosines, then the three angles' sides
    V c2 = (PX * PX + PY * PY - a2 * a2 - Lk * Lk) / (2 * a2 * Lk);
    Mask reach = (-1 - ROUND_OFF <= c2) & (c2 <= 1 + ROUND_OFF);
    c2 = min_of(one, max_of(trig::splat<V>(-1.0), c2));
    V s2 = sqrt_of(1 - c2 * c2);
    V* Ya = Y + 2 + 3 * a;
    V* Xa = X + 2 + 3 * a;
    Ya[0] = sel(reach, PY, one); Xa[0] = sel(reach, PX, one);
    Ya[1] = sel(reach, s2, one); Xa[1] = sel(reach, c2, one);
    Ya[2] = sel(reach, Lk * s2, one); Xa[2] = sel(reach, a2 + Lk * c2, one);
    V rr = norm2_of(PX, PY), u = a2 + Lk * c2, v = Lk * s2, rho = norm2_of(u, v);
    V cp = sel(rr > 0, PX / rr, one), sp = sel(rr > 0, PY / rr, zero);
    V cl = sel(rho > 0, u / rho, one), sl = sel(rho > 0, v / rho, zero);
    CosSin<V> e[2][2] = {{{cp * cl + sp * sl, sp * cl - cp * sl}, {c2, s2}},
                   {{cp * cl - sp * sl, sp * cl + cp * sl}, {c2, -s2}}};
    rows[a][0] = reach & not_of(out);
    rows[a][1] = reach & not_of(out) & (s2 != 0.0);
    if (a == 1) {
      rows[1][0] = rows[1][0] & not_of(free1);
      rows[1][1] = rows[1][1] & not_of(free1);
    }
    // W = R_1^0^T R_6^0 (dh_matrix_cs, transpose_product)
    const double* row0 = M.row(0);
    double ca = row0[1], sa = row0[2];
    V A[9] = {c1.c, -c1.s * ca, c1.s * sa, c1.s, c1.c * ca, -c1.c * sa, zero, trig::splat<V>(sa),
               trig::splat<V>(ca)};
    V W[9];
    for (int rr_ = 0; rr_ < 3; ++rr_)
      for (int cc = 0; cc < 3; ++cc)
        W[3 * rr_ + cc] = A[rr_] * element<V>(T, cc) + A[3 + rr_] * element<V>(T, 4 + cc) +
                          A[6 + rr_] * element<V>(T, 8 + cc);
    const double* row3 = M.row(2);
    double ca3 = row3[1], sa3 = row3[2];
    for (int i = 0; i < 2; ++i) {
      CosSin<V> g = e[i][0];
      CosSin<V> h{b.c * e[i][1].c - b.s * e[i][1].s, b.s * e[i][1].c + b.c * e[i][1].s};
      // R_6^3 = (R_3^1)^T W of the elbow angles (g, h): the family has alpha_2 = 0, which the
      // model holds as exactly (1, 0) (Robot rounds twists within 1e-12 of a multiple of 90
      // deg), so R_3^1 = R_{z,theta2+theta3} R_{x,alpha3} and R_6^3 = R_{x,alpha3}^T
      // (R_{z,theta23}^T W), of which rows 1 and 2 and r33 are formed (all of it for the
      // general wrist)
      V c = g.c * h.c - g.s * h.s, s = g.s * h.c + g.c * h.s, R[9], U1[3];
      for (int j = 0; j < 3; ++j) {
        R[j] = c * W[j] + s * W[3 + j];
        U1[j] = c * W[3 + j] - s * W[j];
        R[3 + j] = ca3 * U1[j] + sa3 * W[6 + j];
      }
      Mask use = rows[a][i];
      if (general) {                                       // elbow_wrist_rotation's full R
        for (int j = 0; j < 2; ++j) R[6 + j] = ca3 * W[6 + j] - sa3 * U1[j];
        R[8] = ca3 * W[8] - sa3 * U1[2];
        int w = 2 * a + i;
        for (int j = 0; j < 9; ++j) R_w[w][j] = R[j];
        // dh_general_wrist_far
        double c4 = gw->key[0], s4 = gw->key[1], c5 = gw->key[2], s5 = gw->key[3];
        V su2 = R[2] * R[2] + R[5] * R[5], C = (gw->c45 - R[8]) * gw->inv_s45;
        far[w] = su2 > FAR_WRIST;
        reach_w[w] = (C <= 1.0 + EPS) & (C >= -1.0 - EPS);      // cosine()
        C = min_of(one, max_of(trig::splat<V>(-1.0), C));
        V S = sqrt_of((1.0 - C) * (1.0 + C));
        S_w[w] = S;
        Mask fill = use & far[w] & reach_w[w];
        V y[5] = {S, R[5], -c4 * s5 * C - s4 * c5, R[7], s4 * c5 * C + c4 * s5};
        V x[5] = {C, R[2], s5 * S, R[6], s4 * S};
        for (int j = 0; j < per; ++j) {
          Y[8 + per * w + j] = sel(fill, y[j], one);
          X[8 + per * w + j] = sel(fill, x[j], one);
        }
        continue;
      }
      R[8] = ca3 * W[8] - sa3 * U1[2];
      // zyz_args
      V r13 = R[2], r23 = R[5], hh = norm2_of(r13, r23);
      Mask singular = hh < ZYZ_SINGULAR;
      V cf = sel(singular, one, r13 / hh), sf = sel(singular, zero, r23 / hh);
      V* Yw = Y + 8 + 3 * (2 * a + i);
      V* Xw = X + 8 + 3 * (2 * a + i);
      Yw[0] = sel(use, sel(singular, zero, r23), one);
      Xw[0] = sel(use, sel(singular, one, r13), one);
      Yw[1] = sel(use, abs_of(cf * r13 + sf * r23), one);
      Xw[1] = sel(use, R[8], one);
      Yw[2] = sel(use, cf * R[3] - sf * R[0], one);
      Xw[2] = sel(use, cf * R[4] - sf * R[1], one);
    }
  }
  trig::atan2_n(reinterpret_cast<const double*>(Y), reinterpret_cast<const double*>(X), ang,
                general ? L * (8 + wrist_slots) : 20 * L);
  for (int t = 0; t < L; ++t) {
    Table& Tt = Th[t];
    long kt = 0;
    // the general wrist's rows (ZyzRows) on a queue of the lane's own: its five slots per arm
    // solution, then general_wrist_defer's where the wrist is near its singular directions
    Atan2Queue Aq;
    ZyzRows zw[4];
    if (general) {
      bool near = false;
      for (int w = 0; w < 4; ++w) near |= lane(rows[w / 2][w % 2], t) && !lane(far[w], t);
      Aq.m = wrist_slots;
      for (int j = 0; j < wrist_slots; ++j) Aq.ang[j] = ang[L * (8 + j) + t];
      if (near)                            // Aq.run() below takes them all again
        for (int j = 0; j < wrist_slots; ++j) {
          Aq.Y[j] = at(Y[8 + j], t);
          Aq.X[j] = at(X[8 + j], t);
        }
      for (int w = 0; w < 4; ++w) {
        zw[w].m = 0;
        if (!lane(rows[w / 2][w % 2], t)) continue;
        if (!lane(far[w], t)) {
          double R[9], L[9];
          for (int j = 0; j < 9; ++j) R[j] = at(R_w[w][j], t);
          dh_wrist_matrix(*gw, R, L);
          general_wrist_defer(gw->axes, L, theta4_free[t], Aq, zw[w]);
        } else if (lane(reach_w[w], t)) {
          far_wrist_rows(per * w, at(S_w[w], t), gw->mirrored, zw[w]);
        }
      }
      if (near) Aq.run();                  // atan2 of the same arguments: the same angles
    }
    for (int a = 0; a < 2; ++a) {
      double g[3] = {ang[L * (2 + 3 * a) + t], ang[L * (3 + 3 * a) + t],
                     ang[L * (4 + 3 * a) + t]}, tt[2][2];
      two_link_rows(g, tt);
      for (int i = 0; i < 2; ++i) {
        if (!lane(rows[a][i], t)) continue;
        double arm[3] = {ang[L * a + t], tt[i][0], tt[i][1] + beta};
        int w = 8 + 3 * (2 * a + i);
        double zyz[3] = {ang[L * w + t], ang[L * (w + 1) + t], ang[L * (w + 2) + t]};
        kt += arm_rows(M, Tt, kt, arm, zyz, theta4_free[t],
                       general ? &zw[2 * a + i] : nullptr, &Aq);
      }
    }
    k[t] = kt;
  }
}

// One target's candidates into Th; returns their number.
inline long spherical_wrist(const Model& M, const double* T, double theta1_free,
                            double theta4_free, Table Th) {
  const double* ends[1] = {T};
  long k;
  spherical_wrist_kernel<double>(M, ends, &theta1_free, &theta4_free, &Th, &k);
  return k;
}

}  // namespace dhk
