// A spherical wrist at joint 4 in axis form (ZYZ angles, or the general wrist whose axes meet
// at other angles), the rotation it must produce (wrist_matrix), and the rows of a positioning
// arm followed by its wrists: what the wrist-partitioned families share. Written once for one
// target (V = double) and four (V = trig::V4).
#pragma once

#include "ik/subproblems.hpp"

namespace dhk {

// The up to two rows of the wrist at joint 4 in each lane, their atan2s queued: q_a, q_b, q_c
// (joints 4, 5 and sigma times joint 6) by wrist_angles once the queue ran. In the basis x =
// h_b x h_a, y = h_b, z = h_a, the rotation W the wrist must produce is R_z(q_a) R_y(q_b)
// R_z(sigma q_c) = B^T W B = L (wrist_matrix): ZYZ Euler angles (Spong eq. 2.27-2.29) with the
// second solution (q_a + pi, -q_b, q_c + pi); at q_b = 0 or pi (`flat`) only the sum or
// difference of q_a and q_c is fixed and q_a = free_a. Another wrist (C.gw.ok) has its own two
// (general_wrist_lanes).
template <class V> struct WristOf {
  MaskOf<V> ok[2];               // row j
  AngleOf<V> a[2];               // q_a (the ZYZ rows': a[0] for both)
  long b, c[2];                  // q_b's slot (both rows), q_c's (the ZYZ rows': c[0])
  MaskOf<V> flat, down;          // ZYZ: q_b = 0 or (down) pi
  double phi, sigma;             // the general wrist's q_b = phi +- beta; joint 6 = sigma q_c
  bool zyz;
};

template <class V>
DHK_INLINE void zyz_lanes(const V* L, V free_a, MaskOf<V> use, Atan2Lanes<V>& A, WristOf<V>& z) {
  using trig::sel;
  V sb2 = L[2] * L[2] + L[5] * L[5], sb = sqrt_of(sb2), cb = L[8];
  // q_b away from 0 and pi: any sin q_b that is not round-off's (the rows below keep the pose
  // where q_a is ill-conditioned), so that q_b = 0 or pi costs at most that sine in the pose
  MaskOf<V> far = sb2 > ZYZ_SINGULAR * ZYZ_SINGULAR, up = cb > 0.0;
  // q_c from R_y(-q_b) R_z(-q_a) L e_1 = R_z(sigma q_c) e_1, not from L's row 3 alone: the
  // errors of q_a and q_c near q_b = 0 then cancel in the pose. Flat: R_z(q_a + sigma q_c)
  // (up) or R_z(q_a - sigma q_c) R_y(pi)
  V inv = 1.0 / sb, ca = L[2] * inv, sa = L[5] * inv, x = ca * L[0] + sa * L[3];
  z.zyz = true;
  z.flat = not_of(far);
  z.down = not_of(up);
  z.a[0].fixed = z.flat;                                 // (its cos and sin: not needed)
  z.a[0].value = free_a;
  z.a[0].slot = A.add_where(use & far, L[5], L[2]);
  z.b = A.add_where(use & far, sb, cb);
  z.c[0] = A.add_where(use, sel(far, ca * L[3] - sa * L[0], trig::negate_if(z.down, L[3])),
                       sel(far, cb * x - sb * L[6], trig::negate_if(z.down, L[0])));
  z.ok[0] = use;
  z.ok[1] = use & far;
}

// A wrist at joint 4 not in ZYZ form (C.gw.ok), from wrist_matrix's L = B_l^T W B_r, columns
// u = B_l^T W h_c and x = B_l^T W x_c. rot(h_a, q_a) rot(h_b, q_b) rot(h_c, q_c) = W gives
// h_a . rot(h_b, q_b) h_c = u_z: q_b = phi +- beta, cos beta = (u_z - C0) / rho (SP4), its
// sine from 1 -+ u_z = |u_xy|^2 / (1 +- u_z) so that it keeps its digits near the singular
// directions; rot(h_a, q_a) turns rot(h_b, q_b) h_c onto W h_c (SP1 in B_l; q_a = free_a
// where either lies along h_a), and rot(h_c, q_c) x_c = R_b^T R_a^T W x_c (in B_r: K), so
// that q_c takes up q_a's error near the singularity.
template <class V>
DHK_INLINE void general_wrist_lanes(const Chain& C, const V* L, V free_a, MaskOf<V> use,
                                    Atan2Lanes<V>& A, WristOf<V>& z) {
  using trig::sel;
  const Chain::GeneralWrist& g = C.gw;
  V ux = L[2], uy = L[5], uz = L[8], su2 = ux * ux + uy * uy, zero = to_lanes<V>(0.0);
  MaskOf<V> up = uz > 0.0;
  V big = sel(up, 1.0 + uz, 1.0 - uz), small = su2 / big;        // 1 +- u_z and 1 -+ u_z
  V f1 = g.e1 + sel(up, small, big), f2 = g.e2 + sel(up, big, small);
  double tol = EPS * g.rho;
  MaskOf<V> reach = use & (f1 >= -tol) & (f2 >= -tol);            // else out of its reach
  V sb = sqrt_of(trig::max_of(zero, f1) * trig::max_of(zero, f2)), cb = uz - g.C0;
  V sbeta = sb * g.inv_rho, cbeta = cb * g.inv_rho;
  z.zyz = false;
  z.phi = g.phi;
  z.sigma = 1.0;
  z.b = A.add_where(reach, sb, cb);
  z.ok[0] = reach;
  z.ok[1] = reach & (sb > 0.0);
  for (int j = 0; j < 2; ++j) {
    double sg = j == 0 ? 1.0 : -1.0;                    // q_b = phi + sg beta
    V c = g.cphi * cbeta - sg * g.sphi * sbeta, s = g.sphi * cbeta + sg * g.cphi * sbeta;
    V px = g.P[0][0] + c * g.P[1][0] + s * g.P[2][0];
    V py = g.P[0][1] + c * g.P[1][1] + s * g.P[2][1];
    // (x, y) = r (cos q_a, sin q_a): w = R_a^T (W x_c in B_l) / r, whose direction q_c reads;
    // q_a = free_a only where a side is round-off's (as the ZYZ wrist's flat case): q_c then
    // takes up q_a's error, which would otherwise cost the pose that side's length
    double flat = ZYZ_SINGULAR * ZYZ_SINGULAR;
    const AngleOf<V>& a = z.a[j] = angle_of_sides(
        px * uy - py * ux, px * ux + py * uy, (su2 < flat) | (px * px + py * py < flat), free_a,
        A);
    V w[3] = {a.cs.c * L[0] + a.cs.s * L[3], a.cs.c * L[3] - a.cs.s * L[0], L[6]};
    V t[2];
    for (int i = 0; i < 2; ++i) {
      const double *k0 = g.K[0][i], *k1 = g.K[1][i], *k2 = g.K[2][i];
      t[i] = (k0[0] * w[0] + k0[1] * w[1] + k0[2] * w[2]) +
             c * (k1[0] * w[0] + k1[1] * w[1] + k1[2] * w[2]) -
             s * (k2[0] * w[0] + k2[1] * w[1] + k2[2] * w[2]);
    }
    z.c[j] = A.add_where(z.ok[j], t[1], t[0]);
  }
}

// The wrist at joint 4 (axes 4, 5, 6 through one point) from wrist_matrix's L where `use`:
// ZYZ angles, or the general form (no rows where axis 5 is parallel to axis 4 or 6: not a
// wrist).
template <class V>
DHK_INLINE void wrist4_lanes(const Chain& C, const V* L, V free_a, MaskOf<V> use,
                             Atan2Lanes<V>& A, WristOf<V>& z) {
  if (C.zyz[3]) {
    zyz_lanes(L, free_a, use, A, z);
    z.sigma = C.sigma[3];
    return;
  }
  if (C.gw.ok) {
    general_wrist_lanes(C, L, free_a, use, A, z);
    return;
  }
  z.zyz = false;
  z.ok[0] = z.ok[1] = no_lanes<V>();
}

// Row j's joints 4, 5, 6 of a wrist after the queue ran.
template <class V>
DHK_INLINE void wrist_angles(const WristOf<V>& z, const Atan2Lanes<V>& A, int j, V* q) {
  using trig::sel;
  V qa, qb, qc;
  if (z.zyz) {
    V b = A.all(z.b), c = A.all(z.c[0]), fa = z.a[0].value, pi = to_lanes<V>(M_PI);
    if (j == 0) {
      qa = z.a[0].angle(A);
      qb = sel(z.flat, sel(z.down, pi, to_lanes<V>(0.0)), b);
      qc = sel(z.flat, sel(z.down, fa - c, c - fa), c);
    } else {                                     // (row 1 only where not flat: a's slot)
      qa = M_PI + A.all(z.a[0].slot);
      qb = -b;
      qc = M_PI + c;
    }
  } else {
    qa = z.a[j].angle(A);
    qb = z.phi + (j == 0 ? 1.0 : -1.0) * A.all(z.b);
    qc = A.all(z.c[j]);
  }
  q[0] = qa;
  q[1] = qb;
  q[2] = z.sigma * qc;
}

// R_G b_j of the wrist basis at joint 4 (j = 0, 2), once per target: what wrist_targets turns.
template <class V> struct WristBasis {
  Vec3<V> RB[3];
};
template <class V>
DHK_INLINE WristBasis<V> wrist_basis(const Chain& C, const MotionOf<V>& G) {
  WristBasis<V> B;
  for (int j : {0, 2}) B.RB[j] = G.R * C.wb[j];
  return B;
}

// wrist_matrix's N_j = R_1^T R_G b_j (joint 1 revolute at (cos, sin) c1): what the wrist's L
// needs of the target and q_1.
template <class V>
DHK_INLINE void wrist_targets(const Chain& C, const WristBasis<V>& B, CosSin<V> c1,
                              Vec3<V>* N) {
  for (int j : {0, 2}) N[j] = C.prismatic[0] ? B.RB[j] : rotate(C.h[0], -c1, B.RB[j]);
}

// wrist_matrix's L = B_l^T W B_r for the wrist at joint 4 without forming W = R_3^T R_2^T
// R_1^T R_G: entry (i, j) is l_i . (R_3^T R_2^T N_j) (wrist_targets' N_j; joints 2 and 3 at
// (cos, sin) c2, c3), R_2 R_3 being one rotation about h_2 by q_2 + sigma q_3 (c23) where the
// axes are parallel (wrist_matrix_23). Only its columns 1 and 3, which the wrists read, are
// formed.
template <class V>
DHK_INLINE void wrist_matrix_23(const Chain& C, const Vec3<V>* N, CosSin<V> c23, V* L) {
  for (int j : {0, 2}) {
    Vec3<V> v = rotate(C.h[1], -c23, N[j]);
    for (int i = 0; i < 3; ++i) L[3 * i + j] = dot(C.wl[i], v);
  }
}

template <class V>
DHK_INLINE void wrist_matrix(const Chain& C, const Vec3<V>* N, CosSin<V> c2, CosSin<V> c3,
                             V* L) {
  if (C.parallel23)
    return wrist_matrix_23(C, N, {c2.c * c3.c - C.sigma23 * c2.s * c3.s,
                                  c2.s * c3.c + C.sigma23 * c2.c * c3.s}, L);
  for (int j : {0, 2}) {
    Vec3<V> v = N[j];                            // R_3^T R_2^T v
    if (!C.prismatic[1]) v = rotate(C.h[1], -c2, v);
    if (!C.prismatic[2]) v = rotate(C.h[2], -c3, v);
    for (int i = 0; i < 3; ++i) L[3 * i + j] = dot(C.wl[i], v);
  }
}

// Rows k.. of Q: the seed with the arm's joints q1, q2, q3 (their cos and sin in cs) and
// each row of its wrist at joint 4 (one target: wrist_general's).
inline void arm_then_wrist(const Chain& C, const Motion& G, const double* seed, double q1,
                           double q2, double q3, double* Q, long& k, const CS* cs) {
  Vec N[3];
  wrist_targets<double>(C, wrist_basis<double>(C, G), cs[0], N);
  double L[9];
  wrist_matrix<double>(C, N, cs[1], cs[2], L);
  Atan2Queue A;
  WristOf<double> z;
  wrist4_lanes<double>(C, L, seed[3], true, A, z);
  A.run();
  for (int r = 0; r < 2 && k < MAX_SOLUTIONS; ++r) {
    if (!z.ok[r]) continue;
    double* row = Q + C.n * k++;
    copy_row(seed, C.n, row);
    row[0] = q1;
    row[1] = q2;
    row[2] = q3;
    wrist_angles(z, A, r, row + 3);
  }
}

}  // namespace dhk
