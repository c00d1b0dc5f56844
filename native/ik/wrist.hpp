// A spherical wrist at joint 4 in axis form (ZYZ angles, or the general wrist whose axes meet
// at other angles), the rotation it must produce (zyz_matrix), and the rows of a positioning
// arm followed by its wrists: what the wrist-partitioned families share.
#pragma once

#include "ik/subproblems.hpp"

namespace dhk {

// The rows of a wrist with C.zyz[w]: in the basis x = h_b x h_a, y = h_b, z = h_a, the
// rotation W the wrist must produce is R_z(q_a) R_y(q_b) R_z(sigma q_c) = B^T W B = L
// (zyz_matrix), ZYZ Euler angles (Spong eq. 2.27-2.29) with the second solution (q_a + pi,
// -q_b, q_c + pi); at q_b = 0 or pi only the sum or difference of q_a and q_c is fixed and
// q_a = free_a. zyz_defer queues their atan2s (wrist4_defer picks it or the general wrist);
// emit_wrist appends the rows to Q.
struct ZyzRows {
  Lazy a[2], b[2], c[2];
  int m;
};


inline void zyz_defer(const double* L, double free_a, Atan2Queue& A, ZyzRows& z) {
  double sb2 = L[2] * L[2] + L[5] * L[5], sb = std::sqrt(sb2), cb = L[8];
  if (sb2 > ROUND_OFF_SQ) {                                   // q_b away from 0 and pi
    // q_c from R_y(-q_b) R_z(-q_a) L e_1 = R_z(sigma q_c) e_1, not from L's row 3 alone: the
    // errors of q_a and q_c near q_b = 0 then cancel in the pose
    double inv = 1.0 / sb, ca = L[2] * inv, sa = L[5] * inv, x = ca * L[0] + sa * L[3];
    long a = A.add(L[5], L[2]), b = A.add(sb, cb), c = A.add(ca * L[3] - sa * L[0],
                                                                cb * x - sb * L[6]);
    z.a[0] = lazy(a);
    z.b[0] = lazy(b);
    z.c[0] = lazy(c);
    z.a[1] = lazy(a, -1, 1.0, 1.0, M_PI);
    z.b[1] = lazy(b, -1, -1.0);
    z.c[1] = lazy(c, -1, 1.0, 1.0, M_PI);
    z.m = 2;
  } else if (cb > 0.0) {                               // R_z(q_a + sigma q_c)
    z.a[0] = known(free_a);
    z.b[0] = known(0.0);
    z.c[0] = lazy(A.add(L[3], L[0]), -1, 1.0, 1.0, -free_a);
    z.m = 1;
  } else {                                             // R_z(q_a - sigma q_c) R_y(pi)
    z.a[0] = known(free_a);
    z.b[0] = known(M_PI);
    z.c[0] = lazy(A.add(-L[3], -L[0]), -1, -1.0, 1.0, free_a);
    z.m = 1;
  }
}

// A wrist at joint 4 not in ZYZ form (C.gw.ok), from zyz_matrix's L = B_l^T W B_r, columns
// u = B_l^T W h_c and x = B_l^T W x_c. rot(h_a, q_a) rot(h_b, q_b) rot(h_c, q_c) = W gives
// h_a . rot(h_b, q_b) h_c = u_z: q_b = phi +- beta, cos beta = (u_z - C0) / rho (SP4), its
// sine from 1 -+ u_z = |u_xy|^2 / (1 +- u_z) so that it keeps its digits near the singular
// directions; rot(h_a, q_a) turns rot(h_b, q_b) h_c onto W h_c (SP1 in B_l; q_a = free_a
// where either lies along h_a), and rot(h_c, q_c) x_c = R_b^T R_a^T W x_c (in B_r: K), so
// that q_c takes up q_a's error near the singularity.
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

// Rows k.. of Q: copies of row `base` with wrist w's deferred angles (joint w + 2's times
// sigma); k advances past them.
inline int emit_wrist(long w, const ZyzRows& z, double sigma, const Atan2Queue& A, double* Q,
                      long n, long base, long& k) {
  for (int j = 0; j < z.m && k < MAX_SOLUTIONS; ++j) {
    double* row = Q + n * k;
    if (row != Q + n * base) copy_row(Q + n * base, n, row);
    row[w] = z.a[j].of(A);
    row[w + 1] = z.b[j].of(A);
    row[w + 2] = sigma * z.c[j].of(A);
    ++k;
  }
  return z.m;
}

// The wrist at joint 4 (axes 4, 5, 6 through one point) from zyz_matrix's L: ZYZ angles, or
// the general form (no rows where axis 5 is parallel to axis 4 or 6: not a wrist). Its rows'
// joint 6 is sigma times the queued angle (emit_wrist).
inline double wrist4_defer(const Chain& C, const double* L, double free_a, Atan2Queue& A,
                           ZyzRows& z) {
  if (C.zyz[3]) {
    zyz_defer(L, free_a, A, z);
    return C.sigma[3];
  }
  z.m = 0;
  if (C.gw.ok) general_wrist_defer(C, L, free_a, A, z);
  return 1.0;
}


// zyz_matrix's L = B_l^T W B_r for the wrist at joint 4 without forming W = R_3^T R_2^T
// R_1^T R_G: entry (i, j) is l_i . (R_3^T R_2^T N_j) with N_j = R_1^T R_G b_j (R_G b_j made
// once per target, N_j once per theta_1; the joints' cosines and sines in cs), R_2 R_3 being
// one rotation about h_2 by q_2 + sigma q_3 where the axes are exactly parallel. Only its
// columns 1 and 3, which the wrists read, are formed; the others are NaN.
inline void zyz_matrix(const Chain& C, const Motion& G, const CS* cs, double* L) {
  if (!G.rb_ready) {
    for (int j = 0; j < 3; ++j) G.RB[j] = G.R * C.wb[j];
    G.rb_ready = true;
  }
  if (!G.n_ready || G.n_cs.c != cs[0].c || G.n_cs.s != cs[0].s) {
    for (int j = 0; j < 3; ++j) G.N[j] = turned_back(C, cs, 1, G.RB[j]);
    G.n_cs = cs[0];
    G.n_ready = true;
  }
  const Vec *l = C.wl, *N = G.N;
  CS a{};                                        // q_2 + sigma q_3, where exactly parallel
  if (C.parallel23)
    a = {cs[1].c * cs[2].c - C.sigma23 * cs[1].s * cs[2].s,
         cs[1].s * cs[2].c + C.sigma23 * cs[1].c * cs[2].s};
  auto back23 = [&](Vec v) {                     // R_3^T R_2^T v
    if (C.parallel23) return rotate(C.h[1], -a, v);
    if (!C.prismatic[1]) v = rotate(C.h[1], -cs[1], v);
    return C.prismatic[2] ? v : rotate(C.h[2], -cs[2], v);
  };
  for (int j : {0, 2}) {
    Vec V = back23(N[j]);
    for (int i = 0; i < 3; ++i) L[3 * i + j] = dot(l[i], V);
  }
  L[1] = L[4] = L[7] = NAN;
}

// Row k of Q: the seed with the arm's joints q1, q2, q3 (the first of its wrist's rows).
inline double* arm_row(const double* seed, double q1, double q2, double q3, double* Q, long n,
                       long k) {
  double* row = Q + n * k;
  copy_row(seed, n, row);
  row[0] = q1;
  row[1] = q2;
  row[2] = q3;
  return row;
}

inline void arm_then_wrist(const Chain& C, const Motion& G, const double* seed, double q1,
                           double q2, double q3, double* Q, long& k, const CS* cs = nullptr) {
  long n = C.n, base = k;
  double* row = arm_row(seed, q1, q2, q3, Q, n, k);
  CS own[3];
  if (!cs) {
    for (int a = 0; a < 3; ++a) own[a] = cs_of(row[a]);
    cs = own;
  }
  double L[9];
  zyz_matrix(C, G, cs, L);
  Atan2Queue A;
  ZyzRows z;
  double sigma = wrist4_defer(C, L, seed[3], A, z);
  A.run();
  emit_wrist(3, z, sigma, A, Q, n, base, k);
}

// Up to four arm solutions (q_1..q_3 deferred) and their wrists at joint 4, whose atan2s go
// in the caller's queue: the kernels of a positioning arm and a spherical wrist.
struct ArmsAndWrists {
  struct Arm {
    Lazy q[3];
    ZyzRows wrist;
    double sigma;
  } arms[4];
  long m = 0;
  // arm solution (q1, q2, q3), cs their (cos, sin); inlined (a call per arm costs 20 %)
  DHK_INLINE void add(const Chain& C, const Motion& G, Lazy q1, Lazy q2, Lazy q3, const CS* cs,
                      double free_a, Atan2Queue& A) {
    Arm& arm = arms[m++];
    arm.q[0] = q1;
    arm.q[1] = q2;
    arm.q[2] = q3;
    double L[9];
    zyz_matrix(C, G, cs, L);
    arm.sigma = wrist4_defer(C, L, free_a, A, arm.wrist);
  }
  // their rows into Q (after A.run()); returns their number
  long emit(const Atan2Queue& A, const double* seed, double* Q, long n) const {
    long k = 0;
    for (long j = 0; j < m && k < MAX_SOLUTIONS; ++j) {
      const Arm& arm = arms[j];
      arm_row(seed, arm.q[0].of(A), arm.q[1].of(A), arm.q[2].of(A), Q, n, k);
      emit_wrist(3, arm.wrist, arm.sigma, A, Q, n, k, k);
    }
    return k;
  }
};

}  // namespace dhk
