// The three_parallel family in axis form: axes 2, 3, 4 parallel, axes 5 and 6 meeting (UR and its
// clones).
#pragma once

#include "ik/subproblems.hpp"

namespace dhk {

// Axes 2, 3, 4 parallel (direction h, signs s_i = h_i . h) and axes 5, 6 meeting at w0: UR
// and its clones, any offsets. g_2..g_4 keep h components: h . g_1^-1(w_t) = h . w0 gives q_1
// (SP4); h . R_1^T R_G h_6 = h . rot(h_5, q_5) h_6 gives q_5 (SP4); h^T R_1^T R_G =
// h^T R_5 R_6 gives q_6 (SP1); R_234 (an angle about h) and the point of axis 4 leave a planar
// 2R problem for q_2, q_3 (SP3, SP1), and q_4 = (angle - s_2 q_2 - s_3 q_3) / s_4.
inline long three_parallel(const Chain& C, const Motion& G, const double* seed, double* Q) {
  long n = C.n;
  const Vec& h = C.h[1];
  double s3 = dot(C.h[2], h) > 0 ? 1.0 : -1.0, s4 = dot(C.h[3], h) > 0 ? 1.0 : -1.0;
  Vec w0 = meeting_point(C.r[4], C.h[4], C.r[5], C.h[5]);
  Vec wt = G(w0), Rh6 = G.R * C.h[5];
  const Vec &h1 = C.h[0], &r1 = C.r[0], &h5 = C.h[4], &h6 = C.h[5];
  // every atan2 of the up to 8 solutions in one queue; each angle's (cos, sin) from its sides
  Atan2Queue A;
  Lazy t1[2], t5[2], t3[2];
  CS c1[2], c5[2], c3[2];
  struct Row {
    Lazy q1, q2, q3, q5, tau6, phi;             // tau6 = -q_6
  } rows[MAX_SOLUTIONS];
  long k = 0;
  int n1 = sp4_defer(wt - r1, h, h1, dot(h, w0 - r1), A, t1, c1, C.reach);
  Vec v = across(h);
  Vec hv = cross(h, v);
  for (int a = 0; a < n1; ++a) {
    Vec u = r1 + rotate(h1, -c1[a], wt - r1);                 // g_1^-1 w_t
    Vec g6 = rotate(h1, -c1[a], Rh6);                         // R_1^T R_G h_6
    Vec rhs = G.R.t(rotate(h1, c1[a], h));
    // R_G^T R_1 of v and of h x v: the basis across h that R_234's angle is read in
    Vec Bv = G.R.t(rotate(h1, c1[a], v)), Bhv = G.R.t(rotate(h1, c1[a], hv));
    int n5 = sp4_defer(h, h6, h5, dot(h, g6), A, t5, c5, C.reach);
    for (int b = 0; b < n5; ++b) {
      // R_6^T R_5^T h = R_G^T R_1 h
      CS c6, cphi;                                            // c6: the angle -q_6
      Lazy tau6 = sp1_defer(rotate(h5, -c5[b], h), rhs, h6, -seed[5], A, c6);
      // R_234 = R_1^T R_G R_6^T R_5^T: its angle about h turns v onto R_234 v (SP1, v and
      // h x v being a basis across h), R_234 v . b = (R_6^T R_5^T v) . (R_G^T R_1 b)
      Vec z = rotate(h6, c6, rotate(h5, -c5[b], v));
      double px = dot(z, Bv), py = dot(z, Bhv), pr = std::sqrt(px * px + py * py);
      Lazy phi = pr < ROUND_OFF ? known(0.0) : lazy(A.add(py, px));
      cphi = pr < ROUND_OFF ? CS{1.0, 0.0} : CS{px / pr, py / pr};
      Vec v4 = u - rotate(h, cphi, w0 - C.r[3]);              // where the point r_4 must go
      Vec r2v = level(C.r[1], h, v4);
      int n3 = sp3_defer(C.r[3] - C.r[2], r2v - C.r[2], C.h[2], norm(perp(v4 - C.r[1], h)), A,
                         t3, c3, C.reach);
      for (int c = 0; c < n3 && k < MAX_SOLUTIONS; ++c) {
        Vec x = C.r[2] + rotate(C.h[2], c3[c], C.r[3] - C.r[2]);   // g_3 r_4
        CS c2;
        rows[k++] = {t1[a], sp1_defer(x - C.r[1], v4 - C.r[1], h, seed[1], A, c2), t3[c],
                     t5[b], tau6, phi};
      }
    }
  }
  A.run();
  for (long j = 0; j < k; ++j) {
    const Row& r = rows[j];
    double* row = Q + n * j;
    double q2 = r.q2.of(A), q3 = r.q3.of(A);
    row[0] = r.q1.of(A);
    row[1] = q2;
    row[2] = q3;
    row[3] = (r.phi.of(A) - q2 - s3 * q3) * s4;
    row[4] = r.q5.of(A);
    row[5] = -r.tau6.of(A);
  }
  return k;
}

}  // namespace dhk
