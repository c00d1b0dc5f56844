// The wrist_2_3_parallel family in axis form: axes 2 and 3 parallel, axes 4, 5, 6 meeting (PUMA,
// KUKA, ABB, Fanuc, Staubli...), written once for one target (V = double) and four (V =
// trig::V4: the batch).
#pragma once

#include "ik/wrist.hpp"

namespace dhk {

// Axes 4, 5, 6 meet at c0 (spherical wrist) and axes 2 and 3 are parallel (axis 1 is not):
// PUMA, KUKA, ABB, Fanuc, Staubli... with any offsets. Rotations about axes parallel to h_2
// keep the h_2 component of a point, so h_2 . g_1^-1(c) = h_2 . c0 gives q_1 (SP4); the
// distance of g_3 c0 from axis 2 gives q_3 (SP3), then q_2 (SP1) and the wrist (Spong sec.
// 3.3's decoupling). Each lane t: its candidates (up to 8 rows of n) into Q[t], their number
// into k[t]; seed[t] gives q_1 with the wrist centre on axis 1, q_2 where it is on axis 2 and
// q_4 at the wrist singularity.
template <class V>
DHK_INLINE void wrist_2_3_parallel_lanes(const Chain& C, const MotionOf<V>& G,
                                         const double* const seed[], double* const Q[],
                                         long* k) {
  constexpr int L = Lanes<V>::n;
  using Mask = MaskOf<V>;
  const Vec &h1 = C.h[0], &h2 = C.h[1], &h3 = C.h[2], &r1 = C.r[0], &r2 = C.r[1];
  V seed1, seed2, seed4;
  for (int t = 0; t < L; ++t) {
    at(seed1, t) = seed[t][0];
    at(seed2, t) = seed[t][1];
    at(seed4, t) = seed[t][3];
  }
  Vec3<V> t = G(C.c0) - r1;                                    // c_t - r_1
  V th1 = dot(h1, t);
  // every atan2 of the up to 4 arm solutions and their wrists, in one queue
  Atan2Lanes<V> A;
  PairOf<V> t1 = sp4_lanes(t, h2, h1, to_lanes<V>(C.d4), A, C.reach);   // h_2 . g_1^-1 c_t
  Mask on1 = norm(t - th1 * h1) < EPS;          // wrist centre on axis 1: q_1 is free
  t1.ok[0] = t1.ok[0] | on1;
  t1.ok[1] = t1.ok[1] & not_of(on1);
  for (int l = 0; l < L; ++l)
    if (lane(on1, l)) {
      CS e = cs_of(get(seed1, l));
      at(t1.cs[0].c, l) = e.c;
      at(t1.cs[0].s, l) = e.s;
    }
  Vec3<V> h1_t = cross(h1, t);
  PairOf<V> t3[2];
  AngleOf<V> t2[4];
  WristOf<V> wrist[4];
  Mask row[8];
  for (int m = 0; m < 8; ++m) row[m] = on1 & not_of(on1);
  for (int a = 0; a < 2; ++a) {
    if (!any_of(t1.ok[a]) || C.np3 < ROUND_OFF) continue;
    const CosSin<V>& e = t1.cs[a];                              // u = g_1^-1 c_t (Rodrigues)
    Vec3<V> w = (r1 - r2) + (e.c * t - e.s * h1_t + ((1.0 - e.c) * th1) * h1);   // u - r_2
    V wh = dot(h2, w);
    // SP3: |g_3 c0 - r_2u| = |u across axis 2|, r_2u = r_2 + wh h_2 (u's level on axis 2)
    Vec3<V> q3 = (r2 - C.r[2]) + wh * h2, q3_across = q3 - dot(h3, q3) * h3;
    Vec3<V> w_across = w - wh * h2;
    V nq = norm(q3_across), dk = C.d3 - dot(h3, q3), dist2 = dot(w_across, w_across);
    V c = (C.np3 * C.np3 + nq * nq + dk * dk - dist2) / (2.0 * C.np3 * nq);
    Mask ok3 = t1.ok[a] & (nq >= ROUND_OFF) & cosine_lanes(c, C.reach);
    V y = dot(C.h3_pp3, q3_across), x = dot(C.pp3, q3_across);
    const PairOf<V>& P3 = t3[a] = pair_lanes(y, x, norm2_of(x, y), c, ok3, A);
    Vec3<V> N[3];
    wrist_targets(C, G, e, N);
    for (int b = 0; b < 2; ++b) {
      int j = 2 * a + b;
      if (!any_of(P3.ok[b])) continue;
      const CosSin<V>& f = P3.cs[b];                            // g_3 c0 - r_2 (Rodrigues)
      Vec3<V> g3 = (C.r[2] - r2) + (f.c * C.p3 + f.s * C.h3_p3 + ((1.0 - f.c) * C.d3) * h3);
      t2[j] = sp1_lanes(perp(g3, h2), perp(w, h2), h2, seed2, A);
      V Lw[9];
      wrist_matrix(C, N, t2[j].cs, f, Lw);
      wrist4_lanes(C, Lw, seed4, P3.ok[b], A, wrist[j]);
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
    q[0] = L == 1 && lane(on1, 0) ? seed1 : trig::sel(on1, seed1, t1.angle(A, a));
    q[1] = t2[j].angle(A);
    q[2] = t3[a].angle(A, b);
    wrist_angles(wrist[j], A, m % 2, q + 3);
  }
  emit_rows<V, 8, 6>(row, rows, C.n, Q, k);
}

// Four targets' (the batch), with the instructions the CPU has.
DHK_CLONES inline void wrist_2_3_parallel_four(const Chain& C, const MotionOf<trig::V4>& G,
                                               const double* const seed[4], double* const Q[4],
                                               long* k) {
  wrist_2_3_parallel_lanes<trig::V4>(C, G, seed, Q, k);
}

inline long wrist_2_3_parallel(const Chain& C, const Motion& G, const double* seed, double* Q) {
  return one_target<wrist_2_3_parallel_lanes<double>>(C, G, seed, Q);
}

}  // namespace dhk
