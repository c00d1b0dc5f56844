// The wrist_1_2_intersecting family in axis form: axes 1 and 2 meeting, axes 4, 5, 6 meeting (the
// Stanford arm and its kin), written once for one target (V = double) and four (V = trig::V4:
// the batch).
#pragma once

#include "ik/wrist.hpp"

namespace dhk {

// What depends on the chain alone: its wrist (mark_wrists), the shoulder point s12 and the
// parts of q_3's SP3 that do not depend on the target.
struct Wrist12 {
  Vec s12;
  double sp3_sum, sp3_den, sp3_phi;        // c = (sp3_sum - d^2) / sp3_den, q_3 = phi +- acos c
  CS sp3_cs;
};

inline void prepare_wrist_1_2_intersecting(Chain& C) {
  mark_wrists(C);
  if (C.n < 6) return;
  Wrist12& W = C.own_new<Wrist12>();
  const Vec& h3 = C.h[2];
  W.s12 = meeting_point(C.r[0], C.h[0], C.r[1], C.h[1]);    // NaN where 1 || 2: unused
  Vec p = C.c0 - C.r[2], q = W.s12 - C.r[2], pp = perp(p, h3), qp = perp(q, h3);
  double np = norm(pp), nq = norm(qp), dk = dot(h3, p - q);
  W.sp3_sum = np * np + nq * nq + dk * dk;
  W.sp3_den = np < ROUND_OFF || nq < ROUND_OFF ? 0.0 : 2.0 * np * nq;     // 0: no solution
  double y = dot(h3, cross(pp, qp)), x = dot(pp, qp), r = std::sqrt(x * x + y * y);
  W.sp3_phi = std::atan2(y, x);
  W.sp3_cs = r > 0.0 ? CS{x / r, y / r} : CS{1.0, 0.0};
}

// Axes 4, 5, 6 meet at c0 and axes 1 and 2 meet at s: g_1, g_2 keep s, so |g_3 c0 - s| =
// |c_t - s| gives q_3 (SP3; for a prismatic joint 3, a quadratic), SP2 gives q_1 and q_2, then
// the wrist. Each lane t: its candidates (up to 8 rows of n) into Q[t], their number into
// k[t]; seed[t] gives q_1 where the wrist centre lies on axis 1 and q_4 at the wrist
// singularity.
template <class V>
DHK_INLINE void wrist_1_2_intersecting_lanes(const Chain& C, const MotionOf<V>& G,
                                             const double* const seed[], double* const Q[],
                                             long* k) {
  using Mask = MaskOf<V>;
  const Wrist12& W = C.own<Wrist12>();
  const Vec &c0 = C.c0, &s = W.s12, &h3 = C.h[2];
  V seed1 = element<V>(seed, 0), seed4 = element<V>(seed, 3);
  Vec3<V> e = G(c0) - s;                                       // c_t - s
  V ee = dot(e, e), one = to_lanes<V>(1.0);
  // every atan2 of the up to 4 arm solutions and their wrists, in one queue
  Atan2Lanes<V> A;
  WristBasis<V> RB = wrist_basis(C, G);
  PairOf<V> t3;
  V d3[2];                                      // a prismatic joint 3's values
  Mask ok3[2];
  CosSin<V> c3[2] = {{one, 0.0 * one}, {one, 0.0 * one}};
  if (C.prismatic[2]) {                         // |c0 + q3 h3 - s| = |c_t - s|: a quadratic
    Vec a = c0 - s;
    double B = dot(a, h3);
    V D = B * B - dot(a, a) + ee, root = sqrt_of(trig::max_of(0.0 * one, D));
    d3[0] = -B + root;
    d3[1] = -B - root;
    ok3[0] = D >= -ROUND_OFF;
    ok3[1] = ok3[0] & (root > 0.0);
  } else {                                      // SP3 with the chain's parts
    V c = (W.sp3_sum - ee) / W.sp3_den;
    Mask ok = cosine_lanes(c, C.reach);
    if (!(W.sp3_den > 0.0)) ok = no_lanes<V>();              // c0 or s on axis 3: none
    t3 = pair_at(-1, W.sp3_phi, to_lanes<V>(W.sp3_cs.c), to_lanes<V>(W.sp3_cs.s), c,
                 sqrt_of((1 - c) * (1 + c)), ok, c != 1.0, A);
    for (int b = 0; b < 2; ++b) {
      ok3[b] = t3.ok[b];
      c3[b] = t3.cs[b];
    }
  }
  Sp2Of<V> arm[2];
  WristOf<V> wrist[4];
  Mask row[8];
  for (int m = 0; m < 8; ++m) row[m] = no_lanes<V>();
  for (int b = 0; b < 2; ++b) {
    if (!any_of(ok3[b])) continue;
    Vec3<V> x = C.prismatic[2] ? c0 + d3[b] * h3
                               : C.r[2] + rotate(h3, c3[b], c0 - C.r[2]);   // g_3 c0
    const Sp2Of<V>& S = arm[b] = sp2_lanes(x - s, e, C.h[0], C.h[1], seed1, ok3[b], A,
                                           C.reach);
    for (int a = 0; a < 2; ++a) {
      int j = 2 * b + a;
      if (!any_of(S.ok[a])) continue;
      Vec3<V> N[3];
      wrist_targets(C, RB, S.t1[a].cs, N);
      V Lw[9];
      wrist_matrix(C, N, S.t2[a].cs, c3[b], Lw);
      wrist4_lanes(C, Lw, seed4, S.ok[a], A, wrist[j]);
      row[2 * j] = wrist[j].ok[0];
      row[2 * j + 1] = wrist[j].ok[1];
    }
  }
  A.run();
  V rows[8][6];
  for (int m = 0; m < 8; ++m) {
    if (!any_of(row[m])) continue;
    int j = m / 2, b = j / 2, a = j % 2;
    V* q = rows[m];
    q[0] = arm[b].t1[a].angle(A);
    q[1] = arm[b].t2[a].angle(A);
    q[2] = C.prismatic[2] ? d3[b] : t3.angle(A, b);
    wrist_angles(wrist[j], A, m % 2, q + 3);
  }
  emit_rows<V, 8, 6>(row, rows, C.n, Q, k);
}

DHK_LANES_ENTRY_POINTS(wrist_1_2_intersecting)

}  // namespace dhk
