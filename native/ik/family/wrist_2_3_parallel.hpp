// The wrist_2_3_parallel family in axis form: axes 2 and 3 parallel, axes 4, 5, 6 meeting (PUMA,
// KUKA, ABB, Fanuc, Staubli...).
#pragma once

#include "ik/wrist.hpp"

namespace dhk {

// Axes 4, 5, 6 meet at c0 (spherical wrist) and axes 2 and 3 are parallel (axis 1 is not):
// PUMA, KUKA, ABB, Fanuc, Staubli... with any offsets. Rotations about axes parallel to h_2
// keep the h_2 component of a point, so h_2 . g_1^-1(c) = h_2 . c0 gives q_1 (SP4); the
// distance of g_3 c0 from axis 2 gives q_3 (SP3), then q_2 (SP1) and the wrist.
inline long wrist_2_3_parallel(const Chain& C, const Motion& G, const double* seed, double* Q) {
  const Vec &h1 = C.h[0], &h2 = C.h[1], &h3 = C.h[2], &r1 = C.r[0], &r2 = C.r[1];
  Vec t = G(C.c0) - r1;                                        // c_t - r_1
  double th1 = dot(h1, t);
  // every atan2 of the up to 4 arm solutions and their wrists, in one queue
  Atan2Queue A;
  Lazy t1[2], t3[2];
  CS c1[2], c3[2];
  int n1 = 0;
  {                                    // SP4 (h_2 . g_1^-1 c_t = h_2 . c0), the chain's parts kept
    double a = dot(t, C.h2_across1), b = dot(t, C.h1_h2), R = trig::norm2(a, b);
    double c = R < ROUND_OFF ? 2.0 : (C.d4 - C.k12 * th1) / R;
    if (cosine(c, C.reach)) n1 = pair_defer(b, a, c, A, t1, c1);
  }
  if (norm(t - th1 * h1) < EPS) {      // wrist centre on axis 1: q_1 is free
    t1[0] = known(seed[0]);
    c1[0] = cs_of(seed[0]);
    n1 = 1;
  }
  Vec h1_t = cross(h1, t);
  ArmsAndWrists arms;
  for (int a = 0; a < n1; ++a) {
    const CS& e = c1[a];                                       // u = g_1^-1 c_t (Rodrigues)
    Vec w = (r1 - r2) + (e.c * t - e.s * h1_t + ((1.0 - e.c) * th1) * h1);   // u - r_2
    double wh = dot(h2, w);
    Vec w_across = w - wh * h2;                                // of axis 2
    // SP3: |g_3 c0 - r_2u| = |u across axis 2|, r_2u = r_2 + wh h_2 (u's level on axis 2)
    Vec q3 = (r2 - C.r[2]) + wh * h2, q3_across = q3 - dot(h3, q3) * h3;
    double nq = norm(q3_across), dk = C.d3 - dot(h3, q3), dist = norm(w_across);
    int n3 = 0;
    if (C.np3 >= ROUND_OFF && nq >= ROUND_OFF) {
      double c = (C.np3 * C.np3 + nq * nq + dk * dk - dist * dist) / (2.0 * C.np3 * nq);
      if (cosine(c, C.reach))
        n3 = pair_defer(dot(C.h3_pp3, q3_across), dot(C.pp3, q3_across), c, A, t3, c3);
    }
    for (int b = 0; b < n3; ++b) {
      const CS& f = c3[b];                                     // g_3 c0 - r_2 (Rodrigues)
      Vec x = (C.r[2] - r2) + (f.c * C.p3 + f.s * C.h3_p3 + ((1.0 - f.c) * C.d3) * h3);
      CS cs[3] = {c1[a], {}, f};
      Lazy q2 = sp1_defer(x, w, h2, seed[1], A, cs[1]);
      arms.add(C, G, t1[a], q2, t3[b], cs, seed[3], A);
    }
  }
  A.run();
  return arms.emit(A, seed, Q, C.n);
}

}  // namespace dhk
