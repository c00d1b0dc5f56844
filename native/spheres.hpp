// The bounding-sphere test before an exact collision check (dh_kinematics.collision.scene):
// which pairs of shapes can touch at all. The exact test is coal's; this only keeps it from
// running on shapes far apart.
#pragma once

#include <cmath>
#include <cstdint>

#include "chain.hpp"

namespace dhk {

// Shape s < m hangs from link link_of[s] at local_s: its pose M_s = T_root_link local_s into
// M (m, 4, 4), its sphere's centre M_s centre_s; shapes m.. are fixed, centred at
// fixed_centre. Pair (a, b) of pairs (P, 2) is kept in near (K, 2), in order, where
// |c_a - c_b| <= r_a + r_b + padding; returns K.
inline long near_pairs(const double* links, const int64_t* link_of, const double* local,
                       const double* centre, long m, const double* fixed_centre,
                       const double* radius, const int64_t* pairs, long P, double padding,
                       double* M, double* centres, int64_t* near) {
  for (long s = 0; s < m; ++s) {
    double* Ms = M + 16 * s;
    affine_product(links + 16 * link_of[s], local + 16 * s, Ms);
    const double* c = centre + 3 * s;
    for (int i = 0; i < 3; ++i)
      centres[3 * s + i] = Ms[4 * i] * c[0] + Ms[4 * i + 1] * c[1] + Ms[4 * i + 2] * c[2] +
                           Ms[4 * i + 3];
  }
  long K = 0;
  for (long p = 0; p < P; ++p) {
    int64_t a = pairs[2 * p], b = pairs[2 * p + 1];
    const double* ca = a < m ? centres + 3 * a : fixed_centre + 3 * (a - m);
    const double* cb = b < m ? centres + 3 * b : fixed_centre + 3 * (b - m);
    double dx = ca[0] - cb[0], dy = ca[1] - cb[1], dz = ca[2] - cb[2];
    double reach = radius[a] + radius[b] + padding;   // inf for a plane: always kept
    if (!(dx * dx + dy * dy + dz * dz > reach * reach)) {
      near[2 * K] = a;
      near[2 * K + 1] = b;
      ++K;
    }
  }
  return K;
}

}  // namespace dhk
