// The wrist_2_3_parallel family in axis form: axes 2 and 3 parallel, axes 4, 5, 6 meeting (PUMA,
// KUKA, ABB, Fanuc, Staubli...), written once for one target (V = double) and four (V =
// trig::V4: the batch).
#pragma once

#include "ik/wrist.hpp"

namespace dhk {

// What depends on the chain alone: its wrist (mark_wrists), the plane across h_2 and
// (Wrist23) h_2 . (c0 - r_1) for SP4 of q_1, s3 = h_3 . h_2, the links from axis 2 to axis 3
// and on to c0 across h_2, and the (cos, sin) of minus link 3's angle there at q = 0.
struct Wrist23 {
  double d4, s3;
  TwoLinks links;
  CS back3;
};

inline void prepare_wrist_2_3_parallel(Chain& C) {
  mark_wrists(C);
  prepare_across_axis2(C);
  if (C.n < 6) return;
  Wrist23& W = C.own_new<Wrist23>();
  W.d4 = dot(C.h[1], C.c0 - C.r[0]);
  W.s3 = dot(C.h[2], C.h[1]) > 0 ? 1.0 : -1.0;
  W.links = two_links_of(C.ax2.e, C.r[1], C.r[2], C.c0);
  W.back3 = cs_of(-(W.links.alpha1 + W.links.dalpha));
}

// Axes 4, 5, 6 meet at c0 (spherical wrist) and axes 2 and 3 are parallel (direction h_2;
// axis 1 is not): PUMA, KUKA, ABB, Fanuc, Staubli... with any offsets. Rotations about axes
// parallel to h_2 keep the h_2 component of a point, so h_2 . g_1^-1(c_t) = h_2 . c0 gives q_1
// (SP4); in the plane across h_2, links 2 and 3 must carry c0 to g_1^-1(c_t): a planar 2R
// problem for q_2 and q_3 (Spong Example 3.1, the decoupling of sec. 3.3), then the wrist.
// Each lane t: its candidates (up to 8 rows of n) into Q[t], their number into k[t]; seed[t]
// gives q_1 with the wrist centre on axis 1, q_2 where it is on axis 2 and q_4 at the wrist
// singularity.
template <class V>
DHK_INLINE void wrist_2_3_parallel_lanes(const Chain& C, const MotionOf<V>& G,
                                         const double* const seed[], double* const Q[],
                                         long* k) {
  constexpr int L = Lanes<V>::n;
  using Mask = MaskOf<V>;
  const Vec& h1 = C.h[0];
  const Wrist23& W = C.own<Wrist23>();
  const TwoLinks& K = W.links;
  V seed1 = element<V>(seed, 0), seed2 = element<V>(seed, 1), seed4 = element<V>(seed, 3);
  Vec3<V> t = G(C.c0) - C.r[0];                                // c_t - r_1
  InPlane<V> tp = in_plane(C.ax2, h1, t);
  // every atan2 of the up to 4 arm solutions and their wrists, in one queue
  Atan2Lanes<V> A;
  WristBasis<V> RB = wrist_basis(C, G);
  PairOf<V> t1 = sp4_lanes(t, C.h[1], h1, to_lanes<V>(W.d4), A, C.reach);   // h_2 . g_1^-1 c_t
  Vec3<V> off1 = t - tp.k * h1;
  Mask on1 = dot(off1, off1) < EPS * EPS;       // wrist centre on axis 1: q_1 is free
  t1.ok[0] = t1.ok[0] | on1;
  t1.ok[1] = t1.ok[1] & not_of(on1);
  cs_where(on1, seed1, t1.cs[0]);
  TwoLinkAngles<V> arm[2];
  WristOf<V> wrist[4];
  Mask row[8];
  for (int m = 0; m < 8; ++m) row[m] = no_lanes<V>();
  for (int a = 0; a < 2; ++a) {
    if (!any_of(t1.ok[a])) continue;
    V U[2];                                                     // g_1^-1 c_t - r_2, across h_2
    plane_point(C.ax2, tp, t1.cs[a], U);
    const TwoLinkAngles<V>& E = arm[a] = two_links_lanes(K, U[0], U[1], seed2, t1.ok[a],
                                                         C.reach, A);
    Vec3<V> N[3];
    wrist_targets(C, RB, t1.cs[a], N);
    // R_2 R_3 = rot(h_2, q_2 + s_3 q_3): the direction of link 3 in the plane, from c0's point
    // less the elbow's, l_1 (cos, sin)(atan2(Y, X) -+ lean) = l_1 (X k_1 +- Y k_2, Y k_1 -+ X
    // k_2) / D^2 with (k_1, k_2) = (l_1 + l_2 cos beta, l_2 sin beta), |(k_1, k_2)| = D
    V D2 = U[0] * U[0] + U[1] * U[1], s1 = K.l1 / D2;
    for (int b = 0; b < 2; ++b) {
      int j = 2 * a + b;
      if (!any_of(E.beta.ok[b])) continue;
      V k1 = K.l1 + K.l2 * E.beta.cs[b].c, k2 = K.l2 * E.beta.cs[b].s;
      V ex = s1 * (U[0] * k1 + U[1] * k2), ey = s1 * (U[1] * k1 - U[0] * k2);
      for (int l = 0; l < L; ++l)
        if (!lane(E.far, l)) {                                  // q_2 = seed_2
          CS f = cs_of(get(seed2, l) + K.alpha1);
          at(ex, l) = K.l1 * f.c;
          at(ey, l) = K.l1 * f.s;
        }
      V dx = (U[0] - ex) / K.l2, dy = (U[1] - ey) / K.l2;
      CosSin<V> c23{dx * W.back3.c - dy * W.back3.s, dy * W.back3.c + dx * W.back3.s};
      V Lw[9];
      wrist_matrix_23(C, N, c23, Lw);
      wrist4_lanes(C, Lw, seed4, E.beta.ok[b], A, wrist[j]);
      row[2 * j] = wrist[j].ok[0];
      row[2 * j + 1] = wrist[j].ok[1];
    }
  }
  A.run();
  V rows[8][6];
  for (int m = 0; m < 8; ++m) {
    if (!any_of(row[m])) continue;
    int j = m / 2, a = j / 2, b = j % 2;
    V* q = rows[m];
    V s3q3;
    q[0] = L == 1 && lane(on1, 0) ? seed1 : trig::sel(on1, seed1, t1.angle(A, a));
    two_links_angles(K, arm[a], A, b, q[1], s3q3);
    q[2] = W.s3 * s3q3;
    wrist_angles(wrist[j], A, m % 2, q + 3);
  }
  emit_rows<V, 8, 6>(row, rows, C.n, Q, k);
}

DHK_LANES_ENTRY_POINTS(wrist_2_3_parallel)

}  // namespace dhk
