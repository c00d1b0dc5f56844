// The planar families in axis form: two or three revolute axes, all parallel (Spong Example
// 3.1's elbow manipulator, and with a third link the orientation in the plane), written once
// for one target (V = double) and four (V = trig::V4: the batch).
#pragma once

#include "ik/subproblems.hpp"

namespace dhk {

// What depends on the chain alone: the basis across the axes' direction h = h_1, the signs
// s_i = h_i . h, and the two links (ik/axes.hpp's TwoLinks) from axis 1 to axis 2 and on to
// the point w the first two joints place: the end point (two joints) or axis 3's (three:
// g_3 keeps it, so that it goes to G w).
struct Planar {
  Vec e[2], w;
  double s[3];
  TwoLinks links;
};

inline void prepare_planar(Chain& C) {
  if (C.n != 2 && C.n != 3) return;
  Planar& P = C.own_new<Planar>();
  const Vec& h = C.h[0];
  P.e[0] = across(h);
  P.e[1] = cross(h, P.e[0]);
  for (long i = 0; i < C.n; ++i) P.s[i] = dot(C.h[i], h) > 0 ? 1.0 : -1.0;
  P.w = C.n == 3 ? C.r[2] : Vec{C.M[3], C.M[7], C.M[11]};
  P.links = two_links_of(P.e, C.r[0], C.r[1], P.w);
}

// Each lane t: its candidates (up to 2 rows of n) into Q[t], their number into k[t]; seed[t]
// gives q_1 where the point lies on axis 1 (both links folded onto it). With three joints,
// q_3 = s_3 (phi - q_1 - s_2 q_2), phi R_G's angle about h.
template <class V>
DHK_INLINE void planar_lanes(const Chain& C, const MotionOf<V>& G, const double* const seed[],
                             double* const Q[], long* k) {
  const Planar& P = C.own<Planar>();
  V seed1 = element<V>(seed, 0);                    // each lane's seed q_1
  Vec3<V> d = G(P.w) - C.r[0];
  Atan2Lanes<V> A;
  TwoLinkAngles<V> arm = two_links_lanes(P.links, dot(d, P.e[0]), dot(d, P.e[1]), seed1,
                                         all_lanes<V>(), C.reach, A);
  Vec3<V> Re = G.R * P.e[0];
  long phi = C.n == 3 ? A.add(dot(Re, P.e[1]), dot(Re, P.e[0])) : -1;
  A.run();
  V rows[2][3];
  for (int c = 0; c < 2; ++c) {
    V q1, s2q2;
    two_links_angles(P.links, arm, A, c, q1, s2q2);
    rows[c][0] = q1;
    rows[c][1] = P.s[1] * s2q2;
    if (C.n == 3) rows[c][2] = P.s[2] * (A.all(phi) - q1 - s2q2);
  }
  emit_rows<V, 2, 3>(arm.beta.ok, rows, C.n, Q, k);
}

DHK_LANES_ENTRY_POINTS(planar)

}  // namespace dhk
