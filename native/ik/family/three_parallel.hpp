// The three_parallel family in axis form: axes 2, 3, 4 parallel, axes 5 and 6 meeting (UR and its
// clones), written once for one target (V = double) and four (V = trig::V4: the batch).
#pragma once

#include "ik/subproblems.hpp"

namespace dhk {

// Axes 2, 3, 4 parallel (direction h, signs s_i = h_i . h) and axes 5, 6 meeting at w0: UR
// and its clones, any offsets. g_2..g_4 keep h components: h . g_1^-1(w_t) = h . w0 gives q_1
// (SP4); h . R_1^T R_G h_6 = h . rot(h_5, q_5) h_6 gives q_5 (SP4); h^T R_1^T R_G =
// h^T R_5 R_6 gives q_6 (SP1); R_234 = rot(h, phi) and the point of axis 4 leave a planar
// 2R problem across h for q_2, q_3 (Spong Example 3.1), and q_4 = (phi - q_2 - s_3 q_3) s_4.
//
// What depends on the chain alone is prepared once (ThreeParallel): rot(h_1, q_1) x =
// (h_1 . x) h_1 + cos q_1 (x across h_1) + sin q_1 h_1 x x (eq. 2.46) for the vectors x the
// kernel turns by q_1 (h; v and h x v, the basis across h; the plane's 2R links), and
// rot(h_5, -q_5) of h and v in the same way.
struct ThreeParallel {
  Vec w0, P1, B1, Z[3], f[2];
  double k1, d1, phi5, cp5, sp5, inv_R5, k5, al[2][3], W4[2], s3, s4;
  bool across5;
  TwoLinks links;                                  // links 2 and 3 in the plane across h
};

inline void prepare_three_parallel(Chain& C) {
  prepare_across_axis2(C);
  if (C.n < 6) return;
  ThreeParallel& T = C.own_new<ThreeParallel>();
  const Vec &h = C.h[1], &h1 = C.h[0], &h5 = C.h[4], &h6 = C.h[5];
  const Vec* e = C.ax2.e;                          // the basis across h
  const Vec& v = e[0];
  T.s3 = dot(C.h[2], h) > 0 ? 1.0 : -1.0;
  T.s4 = dot(C.h[3], h) > 0 ? 1.0 : -1.0;
  T.w0 = meeting_point(C.r[4], h5, C.r[5], h6);   // NaN where 5 || 6: unused
  T.k1 = dot(h1, h);
  T.P1 = perp(h, h1);
  T.B1 = cross(h1, h);
  T.d1 = dot(h, T.w0 - C.r[0]);
  // SP4 of q_5: h . rot(h_5, q_5) h_6 = a5 cos + b5 sin + k5
  double a5 = dot(h, perp(h6, h5)), b5 = dot(h, cross(h5, h6));
  double R5 = std::sqrt(a5 * a5 + b5 * b5);
  T.inv_R5 = 1.0 / R5;                             // inf where h_5 || h or h_6: no solution
  T.phi5 = std::atan2(b5, a5);
  T.cp5 = a5 / R5;
  T.sp5 = b5 / R5;
  T.k5 = dot(h5, h6) * dot(h, h5);
  T.across5 = std::fabs(dot(h, h5)) < ROUND_OFF && std::fabs(dot(h6, h5)) < ROUND_OFF;
  // rot(h_5, -q_5) h in a basis f across h_6, and rot(h_5, -q_5) v = Z0 + c Z1 + s Z2
  T.f[0] = across(h6);
  T.f[1] = cross(h6, T.f[0]);
  for (int i = 0; i < 2; ++i) {
    T.al[i][0] = dot(h5, h) * dot(h5, T.f[i]);
    T.al[i][1] = dot(perp(h, h5), T.f[i]);
    T.al[i][2] = -dot(cross(h5, h), T.f[i]);
  }
  T.Z[0] = dot(h5, v) * h5;
  T.Z[1] = perp(v, h5);
  T.Z[2] = -1.0 * cross(h5, v);
  // the 2R links in the plane across h: r_3 - r_2 and r_4 - r_3; and w0 - r_4
  T.links = two_links_of(e, C.r[1], C.r[2], C.r[3]);
  Vec w4 = T.w0 - C.r[3];
  for (int i = 0; i < 2; ++i) T.W4[i] = dot(e[i], w4);
}

// Each lane t: its candidates into Q[t] (up to 8 rows of n), their number into k[t]; seed[t]
// gives q_6 at the wrist singularity and q_2 where the arm folds onto axis 2.
template <class V>
DHK_INLINE void three_parallel_lanes(const Chain& C, const MotionOf<V>& G,
                                     const double* const seed[], double* const Q[], long* k) {
  using Mask = MaskOf<V>;
  const ThreeParallel& T = C.own<ThreeParallel>();
  const Vec& h1 = C.h[0];
  V seed2 = element<V>(seed, 1), seed6 = -element<V>(seed, 5);   // q_2, -q_6 (tau_6)
  // the target's parts the angle q_1 turns: wr = w_t - r_1 (SP4 of q_1, and u = g_1^-1 w_t
  // in the plane across h)
  Vec3<V> wr = G(T.w0) - C.r[0];
  InPlane<V> wp = in_plane(C.ax2, h1, wr);
  // every atan2 of the up to 8 solutions in one queue; each angle's (cos, sin) from its sides
  Atan2Lanes<V> A;
  PairOf<V> t1 = sp4_lanes(wr, C.h[1], h1, to_lanes<V>(T.d1), A, C.reach), t5[2];
  AngleOf<V> tau6[4];                                 // -q_6
  long phi[4];                                        // R_234's angle
  TwoLinkAngles<V> arm[4];                            // q_2, s_3 q_3 of each (q_1, q_5)
  Mask row[8];
  for (int m = 0; m < 8; ++m) row[m] = no_lanes<V>();
  for (int a = 0; a < 2; ++a) {
    if (!any_of(t1.ok[a])) continue;
    V c = t1.cs[a].c, s = t1.cs[a].s;
    V U[2];                                                          // u - r_2, across h
    plane_point(C.ax2, wp, t1.cs[a], U);
    // R_G^T R_1 of h (q_6's target, across h_6: N) and of the basis across h (R_234's)
    Vec3<V> n1 = G.R.t(T.k1 * h1 + c * T.P1 + s * T.B1);
    const AcrossAxis2& P = C.ax2;
    Vec3<V> Bb[2] = {G.R.t(P.k[0] * h1 + c * P.P[0] + s * P.B[0]),
                     G.R.t(P.k[1] * h1 + c * P.P[1] + s * P.B[1])};
    V N[2] = {dot(n1, T.f[0]), dot(n1, T.f[1])}, nn = N[0] * N[0] + N[1] * N[1];
    // q_5: h . rot(h_5, q_5) h_6 = n1 . h_6 (SP4). Where h and h_6 are both across h_5 (UR),
    // the sine side is |N| (R_5 R_6 n1 = h): from the vector, not sqrt(1 - c^2), whose
    // rounding near the wrist singularity (c = 1) would move q_5 by 1e-9 at q_5 = 1e-7
    V c5 = (dot(n1, C.h[5]) - T.k5) * T.inv_R5;
    Mask ok5 = t1.ok[a] & cosine_lanes(c5, C.reach);
    V sa5 = T.across5 ? sqrt_of(nn) : sqrt_of((1 - c5) * (1 + c5));
    const PairOf<V>& P5 = t5[a] = pair_at(-1, T.phi5, to_lanes<V>(T.cp5), to_lanes<V>(T.sp5),
                                          c5, sa5, ok5, sa5 != 0.0, A);   // singular: one q_5
    for (int b = 0; b < 2; ++b) {
      int j = 2 * a + b;
      Mask on = P5.ok[b];
      if (!any_of(on)) continue;
      V c5b = P5.cs[b].c, s5b = P5.cs[b].s;
      // q_6 (SP1 across h_6): R_6^T R_5^T h = R_G^T R_1 h
      V Pq[2] = {T.al[0][0] + c5b * T.al[0][1] + s5b * T.al[0][2],
                 T.al[1][0] + c5b * T.al[1][1] + s5b * T.al[1][2]};
      V pp = Pq[0] * Pq[0] + Pq[1] * Pq[1];
      const AngleOf<V>& g6 = tau6[j] = angle_of_sides(
          Pq[0] * N[1] - Pq[1] * N[0], Pq[0] * N[0] + Pq[1] * N[1],
          (pp < ROUND_OFF_SQ) | (nn < ROUND_OFF_SQ), seed6, A);
      // R_234 = R_1^T R_G R_6^T R_5^T: its angle about h turns v onto R_234 v, read in the
      // basis across h: R_234 v . b = (R_6^T R_5^T v) . (R_G^T R_1 b). R_234 v is a unit
      // vector across h, (cos phi, sin phi): its length is 1 but for rounding (or, on an
      // ideal arm's fold, for the slack of reach), taken out by one Newton step from 1
      Vec3<V> z = rotate(C.h[5], g6.cs, T.Z[0] + c5b * T.Z[1] + s5b * T.Z[2]);
      V px = dot(z, Bb[0]), py = dot(z, Bb[1]), ipr = 1.5 - 0.5 * (px * px + py * py);
      phi[j] = A.add(py, px);
      V cf = px * ipr, sf = py * ipr;
      // where the point r_4 must go, from r_2 across h: u - rot(h, phi) (w0 - r_4)
      V X = U[0] - (cf * T.W4[0] - sf * T.W4[1]), Y = U[1] - (sf * T.W4[0] + cf * T.W4[1]);
      // the 2R problem (Spong Example 3.1): the elbow by the law of cosines, then q_2 from
      // the direction to the point less link 3's lean
      arm[j] = two_links_lanes(T.links, X, Y, seed2, on, C.reach, A);
      const PairOf<V>& E = arm[j].beta;
      row[2 * j] = E.ok[0];
      row[2 * j + 1] = E.ok[1];
    }
  }
  A.run();
  V rows[8][6];
  for (int m = 0; m < 8; ++m) {
    if (!any_of(row[m])) continue;
    int j = m / 2, c = m % 2, a = j / 2, b = j % 2;
    V q2, s3q3;
    two_links_angles(T.links, arm[j], A, c, q2, s3q3);
    V q3 = T.s3 * s3q3;
    V* q = rows[m];
    q[0] = t1.angle(A, a);
    q[1] = q2;
    q[2] = q3;
    q[3] = (A.all(phi[j]) - q2 - T.s3 * q3) * T.s4;
    q[4] = t5[a].angle(A, b);
    q[5] = -tau6[j].angle(A);
  }
  emit_rows<V, 8, 6>(row, rows, C.n, Q, k);
}

DHK_LANES_ENTRY_POINTS(three_parallel)

}  // namespace dhk
