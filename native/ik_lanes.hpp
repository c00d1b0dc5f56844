// Four targets at once: the batch's spherical_wrist with each target in a lane of trig::V4,
// and best_solutions, which runs the four-lane kernels (this one, and ur_lanes of ik/ur.hpp,
// the UR kernel written once for one and four targets). Every lane runs spherical_wrist's
// operations in its order (the same IEEE operations, no FMA: -ffp-contract=off), so its
// candidates are spherical_wrist's bit for bit. This spherical_wrist is still a twin of
// ik_analytic.hpp's: a change to one goes to the other (test_ik_batch.py's four-target test
// compares them bit for bit) until it is written once as ik/ur.hpp's kernel is.
#pragma once

#include "ik_analytic.hpp"

namespace dhk {
namespace lanes4 {

using trig::V4;
using trig::M4;
using trig::sel;

DHK_INLINE V4 splat(double c) { return trig::splat<V4>(c); }
DHK_INLINE V4 sqrt_of(V4 x) {
  return V4{std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3])};
}
DHK_INLINE V4 norm2(V4 x, V4 y) { return sqrt_of(x * x + y * y); }
DHK_INLINE V4 min_of(V4 a, V4 b) { return trig::min_of(a, b); }
DHK_INLINE V4 max_of(V4 a, V4 b) { return trig::max_of(a, b); }
DHK_INLINE V4 abs_of(V4 x) { return trig::abs_of(x); }
DHK_INLINE bool lane(M4 m, int t) { return m[t] != 0; }

struct CS4 {
  V4 c, s;
};

// The lanes of element e of four 4 x 4 transforms.
DHK_INLINE V4 element(const double* const T[4], int e) {
  return V4{T[0][e], T[1][e], T[2][e], T[3][e]};
}

// spherical_wrist's candidates of the four end frames T[t] into Th[t], their numbers into
// k[t]; theta1_free, theta4_free per target as spherical_wrist's. The general wrist (not
// ZYZ) as dh_general_wrist: away from its singular directions in the lanes, near them (rare)
// general_wrist_defer on the lane alone.
DHK_CLONES inline void spherical_wrist(const Model& M, const double* const T[4],
                                       const double* theta1_free, const double* theta4_free,
                                       Table* Th, long* k) {
  bool general = !zyz_wrist(M);
  const DhWrist* gw = general ? &dh_wrist(M) : nullptr;
  int per = general ? far_wrist_slots(gw->mirrored) : 0, wrist_slots = 4 * per;
  double a1 = param(M, 0, 0), d1 = param(M, 0, 3), a2 = param(M, 1, 0), a3 = param(M, 2, 0);
  double d4 = param(M, 3, 3), d6 = param(M, 5, 3);
  double c1a = param(M, 0, 1), s1a = param(M, 0, 2), c3a = param(M, 2, 1), s3a = param(M, 2, 2);
  V4 px = element(T, 3) - d6 * element(T, 2), py = element(T, 7) - d6 * element(T, 6);
  V4 pz = element(T, 11) - d6 * element(T, 10) - d1;
  V4 off = (splat(param(M, 1, 3) + param(M, 2, 3) + d4 * c3a) - c1a * pz) / s1a;
  V4 r = norm2(px, py);
  M4 out = r < abs_of(off) - ROUND_OFF;                       // spherical_wrist's first return 0
  M4 free1 = r < EPS;
  out = out | (free1 & (abs_of(off) > EPS));
  CS4 t1[2];
  {                                                        // shoulder_pair
    V4 sb = max_of(splat(-1.0), min_of(splat(1.0), off / r));
    V4 cb = sqrt_of((1 - sb) * (1 + sb)), cp = px / r, sp = py / r;
    t1[0] = {cp * cb - sp * sb, sp * cb + cp * sb};
    t1[1] = {-(cp * cb + sp * sb), cp * sb - sp * cb};
    for (int t = 0; t < 4; ++t) {
      if (!lane(free1, t)) continue;
      double fs, fc;
      trig::sincos(theta1_free[t], fs, fc);
      for (int a = 0; a < 2; ++a) {
        t1[a].c[t] = fc;
        t1[a].s[t] = fs;
      }
    }
  }
  double L = trig::norm2(a3, s3a * d4);
  CS b{a3 / L, s3a * d4 / L};
  thread_local double beta_y = NAN, beta_x = NAN, beta = 0.0;    // as spherical_wrist's
  if (s3a * d4 != beta_y || a3 != beta_x) {
    beta_y = s3a * d4;
    beta_x = a3;
    beta = trig::atan2(beta_y, beta_x);
  }
  // spherical_wrist's 20 atan2 slots, each four lanes (unused: 1.0, any in-domain pair); with
  // the general wrist its 8 arm slots and then five (or four) per arm solution
  // (dh_general_wrist_far)
  V4 Y[28], X[28];
  double ang[112];
  for (int j = 0; j < 28; ++j) Y[j] = X[j] = splat(1.0);
  M4 far[4], reach_w[4];                                   // per arm solution 2 a + i
  V4 S_w[4], R_w[4][9];
  V4 one = splat(1.0), zero = splat(0.0);
  M4 rows[2][2];                                           // arm solution i of theta_1 a
  for (int a = 0; a < 2; ++a) {
    CS4 c1 = t1[a];
    Y[a] = sel(out, one, c1.s); X[a] = sel(out, one, c1.c);     // (out: never read)
    V4 PX = px * c1.c + py * c1.s - a1;
    V4 PY = c1a * (py * c1.c - px * c1.s) + s1a * pz;
    // two_link_args(PX, PY, a2, L): elbow's law of cosines, then the three angles' sides
    V4 c2 = (PX * PX + PY * PY - a2 * a2 - L * L) / (2 * a2 * L);
    M4 reach = (-1 - ROUND_OFF <= c2) & (c2 <= 1 + ROUND_OFF);
    c2 = min_of(one, max_of(splat(-1.0), c2));
    V4 s2 = sqrt_of(1 - c2 * c2);
    V4* Ya = Y + 2 + 3 * a;
    V4* Xa = X + 2 + 3 * a;
    Ya[0] = sel(reach, PY, one); Xa[0] = sel(reach, PX, one);
    Ya[1] = sel(reach, s2, one); Xa[1] = sel(reach, c2, one);
    Ya[2] = sel(reach, L * s2, one); Xa[2] = sel(reach, a2 + L * c2, one);
    V4 rr = norm2(PX, PY), u = a2 + L * c2, v = L * s2, rho = norm2(u, v);
    V4 cp = sel(rr > 0, PX / rr, one), sp = sel(rr > 0, PY / rr, zero);
    V4 cl = sel(rho > 0, u / rho, one), sl = sel(rho > 0, v / rho, zero);
    CS4 e[2][2] = {{{cp * cl + sp * sl, sp * cl - cp * sl}, {c2, s2}},
                   {{cp * cl - sp * sl, sp * cl + cp * sl}, {c2, -s2}}};
    rows[a][0] = reach & ~out;
    rows[a][1] = reach & ~out & (s2 != 0.0);
    if (a == 1) {
      rows[1][0] = rows[1][0] & ~free1;
      rows[1][1] = rows[1][1] & ~free1;
    }
    // W = R_1^0^T R_6^0 (dh_matrix_cs, transpose_product)
    const double* row0 = M.row(0);
    double ca = row0[1], sa = row0[2];
    V4 A[9] = {c1.c, -c1.s * ca, c1.s * sa, c1.s, c1.c * ca, -c1.c * sa, zero, splat(sa),
               splat(ca)};
    V4 W[9];
    for (int rr_ = 0; rr_ < 3; ++rr_)
      for (int cc = 0; cc < 3; ++cc)
        W[3 * rr_ + cc] = A[rr_] * element(T, cc) + A[3 + rr_] * element(T, 4 + cc) +
                          A[6 + rr_] * element(T, 8 + cc);
    const double* row3 = M.row(2);
    double ca3 = row3[1], sa3 = row3[2];
    for (int i = 0; i < 2; ++i) {
      CS4 g = e[i][0];
      CS4 h{b.c * e[i][1].c - b.s * e[i][1].s, b.s * e[i][1].c + b.c * e[i][1].s};
      // elbow_wrist_rotation (rows 1, 2 and r33 of R_6^3)
      V4 c = g.c * h.c - g.s * h.s, s = g.s * h.c + g.c * h.s, R[9], U1[3];
      for (int j = 0; j < 3; ++j) {
        R[j] = c * W[j] + s * W[3 + j];
        U1[j] = c * W[3 + j] - s * W[j];
        R[3 + j] = ca3 * U1[j] + sa3 * W[6 + j];
      }
      M4 use = rows[a][i];
      if (general) {                                       // elbow_wrist_rotation's full R
        for (int j = 0; j < 2; ++j) R[6 + j] = ca3 * W[6 + j] - sa3 * U1[j];
        R[8] = ca3 * W[8] - sa3 * U1[2];
        int w = 2 * a + i;
        for (int j = 0; j < 9; ++j) R_w[w][j] = R[j];
        // dh_general_wrist_far
        double c4 = gw->key[0], s4 = gw->key[1], c5 = gw->key[2], s5 = gw->key[3];
        V4 su2 = R[2] * R[2] + R[5] * R[5], C = (gw->c45 - R[8]) * gw->inv_s45;
        far[w] = su2 > FAR_WRIST;
        reach_w[w] = (C <= 1.0 + EPS) & (C >= -1.0 - EPS);      // cosine()
        C = min_of(one, max_of(splat(-1.0), C));
        V4 S = sqrt_of((1.0 - C) * (1.0 + C));
        S_w[w] = S;
        M4 fill = use & far[w] & reach_w[w];
        V4 y[5] = {S, R[5], -c4 * s5 * C - s4 * c5, R[7], s4 * c5 * C + c4 * s5};
        V4 x[5] = {C, R[2], s5 * S, R[6], s4 * S};
        for (int j = 0; j < per; ++j) {
          Y[8 + per * w + j] = sel(fill, y[j], one);
          X[8 + per * w + j] = sel(fill, x[j], one);
        }
        continue;
      }
      R[8] = ca3 * W[8] - sa3 * U1[2];
      // zyz_args
      V4 r13 = R[2], r23 = R[5], hh = norm2(r13, r23);
      M4 singular = hh < ZYZ_SINGULAR;
      V4 cf = sel(singular, one, r13 / hh), sf = sel(singular, zero, r23 / hh);
      V4* Yw = Y + 8 + 3 * (2 * a + i);
      V4* Xw = X + 8 + 3 * (2 * a + i);
      Yw[0] = sel(use, sel(singular, zero, r23), one);
      Xw[0] = sel(use, sel(singular, one, r13), one);
      Yw[1] = sel(use, abs_of(cf * r13 + sf * r23), one);
      Xw[1] = sel(use, R[8], one);
      Yw[2] = sel(use, cf * R[3] - sf * R[0], one);
      Xw[2] = sel(use, cf * R[4] - sf * R[1], one);
    }
  }
  trig::atan2_n(reinterpret_cast<const double*>(Y), reinterpret_cast<const double*>(X), ang,
                general ? 4 * (8 + wrist_slots) : 80);
  for (int t = 0; t < 4; ++t) {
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
      for (int j = 0; j < wrist_slots; ++j) Aq.ang[j] = ang[4 * (8 + j) + t];
      if (near)                            // Aq.run() below takes them all again
        for (int j = 0; j < wrist_slots; ++j) {
          Aq.Y[j] = Y[8 + j][t];
          Aq.X[j] = X[8 + j][t];
        }
      for (int w = 0; w < 4; ++w) {
        zw[w].m = 0;
        if (!lane(rows[w / 2][w % 2], t)) continue;
        if (!lane(far[w], t)) {
          double R[9], L[9];
          for (int j = 0; j < 9; ++j) R[j] = R_w[w][j][t];
          dh_wrist_matrix(*gw, R, L);
          general_wrist_defer(gw->axes, L, theta4_free[t], Aq, zw[w]);
        } else if (lane(reach_w[w], t)) {
          far_wrist_rows(per * w, S_w[w][t], gw->mirrored, zw[w]);
        }
      }
      if (near) Aq.run();                  // atan2 of the same arguments: the same angles
    }
    for (int a = 0; a < 2; ++a) {
      double g[3] = {ang[4 * (2 + 3 * a) + t], ang[4 * (3 + 3 * a) + t],
                     ang[4 * (4 + 3 * a) + t]}, tt[2][2];
      two_link_rows(g, tt);
      for (int i = 0; i < 2; ++i) {
        if (!lane(rows[a][i], t)) continue;
        double arm[3] = {ang[4 * a + t], tt[i][0], tt[i][1] + beta};
        int w = 8 + 3 * (2 * a + i);
        double zyz[3] = {ang[4 * w + t], ang[4 * (w + 1) + t], ang[4 * (w + 2) + t]};
        kt += arm_rows(M, Tt, kt, arm, zyz, theta4_free[t],
                       general ? &zw[2 * a + i] : nullptr, &Aq);
      }
    }
    k[t] = kt;
  }
}

// Whether best_solutions serves the family kind on M: spherical_wrist, and ur on the UR
// table's own pattern (ur_exact), on 6-joint tables.
inline bool in_lanes(long kind, const Model& M) {
  const Model& K = M.canon ? canonical_model(M) : M;
  return M.n == 6 && (kind == SPHERICAL_WRIST || (kind == UR && ur_exact(K)));
}

// best_solution of four targets, for the families in_lanes: their
// candidates four at a time, the rest of each as best_solution's (the same answers, bit for
// bit). ok[t], q_out (4, n), ep[t], eo[t].
inline void best_solutions(long kind, const Model& M, const double* const T_0_end[4],
                           const double* const seed[4], const double* lo, const double* hi,
                           double tol_p, double tol_o, bool position_only, bool* ok,
                           double* const q_out[4], double* ep, double* eo) {
  long n = M.n;
  const Model& K = M.canon ? canonical_model(M) : M;
  Flange F(K, true);
  double E[4][16], Q[4][MAX_SOLUTIONS * MAX_AXES], seed_c[4][MAX_AXES] = {};
  double th1[4], th4[4], th6[4];
  const double* ends[4];
  Table Th[4];
  long k[4];
  for (int t = 0; t < 4; ++t) {
    const double* sd = seed[t];
    if (M.canon) {                                          // as candidates()'s
      double Tk[16];
      canonical_input(M, false, T_0_end[t], sd, Tk, seed_c[t]);
      kernel_end(K, F, Tk, E[t]);
      sd = seed_c[t];
    } else {
      kernel_end(K, F, T_0_end[t], E[t]);
    }
    ends[t] = E[t];
    th1[t] = sd[0] + param(K, 0, 4);
    th4[t] = sd[3] + param(K, 3, 4);
    th6[t] = sd[5] + param(K, 5, 4);
    Th[t] = Table{Q[t], n};
  }
  if (kind == UR)
    ur_lanes(K, ends, th6, Th, k, F.last);
  else
    spherical_wrist(K, ends, th1, th4, Th, k);
  for (int t = 0; t < 4; ++t) {
    joint_values_of(Q[t], k[t], K, true);
    if (M.canon) canonical_output(M, false, Q[t], k[t]);
    ok[t] = best_of_candidates(Q[t], k[t], M, T_0_end[t], seed[t], lo, hi, tol_p, tol_o,
                               position_only, q_out[t], ep[t], eo[t]);
  }
}

}  // namespace lanes4
}  // namespace dhk
