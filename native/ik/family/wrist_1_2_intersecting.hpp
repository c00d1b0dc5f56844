// The wrist_1_2_intersecting family in axis form: axes 1 and 2 meeting, axes 4, 5, 6 meeting (the
// Stanford arm and its kin).
#pragma once

#include "ik/wrist.hpp"

namespace dhk {

// Axes 4, 5, 6 meet at c0 and axes 1 and 2 meet at s: g_1, g_2 keep s, so |g_3 c0 - s| =
// |c_t - s| gives q_3 (SP3), SP2 gives q_1 and q_2, then the wrist.
inline long wrist_1_2_intersecting(const Chain& C, const Motion& G, const double* seed,
                                   double* Q) {
  const Vec &c0 = C.c0, &s = C.s12, &h3 = C.h[2];
  Vec ct = G(c0);
  // every atan2 of the up to 4 arm solutions and their wrists, in one queue
  Atan2Queue A;
  Lazy t3[2];
  CS c3[2];
  int n3;
  if (C.prismatic[2]) {                      // |c0 + q3 h3 - s| = |c_t - s|: a quadratic
    Vec a = c0 - s;
    double B = dot(a, h3), D = B * B - dot(a, a) + dot(ct - s, ct - s);
    if (D < -ROUND_OFF) return 0;
    double root = std::sqrt(std::max(0.0, D));
    t3[0] = known(-B + root);
    t3[1] = known(-B - root);
    n3 = root > 0.0 ? 2 : 1;
  } else {                                   // SP3 with the chain's parts
    Vec e = ct - s;
    double c = C.sp3_den > 0.0 ? (C.sp3_sum - dot(e, e)) / C.sp3_den : 2.0;
    n3 = cosine(c, C.reach) ? pair_defer(C.sp3_y, C.sp3_x, c, A, t3, c3) : 0;
  }
  ArmsAndWrists arms;
  for (int b = 0; b < n3; ++b) {
    Vec x = C.prismatic[2] ? c0 + t3[b].offset * h3
                           : C.r[2] + rotate(h3, c3[b], c0 - C.r[2]);   // g_3 c0
    Lazy L1[2], L2[2];
    CS cs1[2], cs2[2];
    int n12 = sp2_defer(x - s, ct - s, C.h[0], C.h[1], seed[0], A, L1, L2, cs1, cs2, C.reach);
    for (int a = 0; a < n12; ++a) {
      CS cs[3] = {cs1[a], cs2[a], C.prismatic[2] ? CS{1.0, 0.0} : c3[b]};
      arms.add(C, G, L1[a], L2[a], t3[b], cs, seed[3], A);
    }
  }
  A.run();
  return arms.emit(A, seed, Q, C.n);
}

}  // namespace dhk
