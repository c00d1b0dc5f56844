// What the DH-table closed forms share: the candidate table, a model's DH values, the 2R
// rows (Spong Example 3.1).
#pragma once

#include "chain.hpp"

namespace dhk {

// A (MAX_SOLUTIONS, n) row-major table of candidates (DH angles, or d for a prismatic joint).
struct Table {
  double* p;
  long n;
  double& operator()(long k, long i) const { return p[k * n + i]; }
};

inline double param(const Model& M, long i, long c) { return M.params[ROW_SIZE * i + c]; }

// The (theta_1, theta_2) rows of two_link from its three angles g: elbow down and up differ
// in the sign of s2 alone, and atan2 is odd in y.
inline void two_link_rows(const double* g, double out[2][2]) {
  out[0][0] = g[0] - g[2];
  out[0][1] = g[1];
  out[1][0] = g[0] + g[2];
  out[1][1] = -g[1];
}

}  // namespace dhk
