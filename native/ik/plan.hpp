// A robot's closed form as dh_kinematics.ik.route builds it once: the arm its kernel solves,
// as joint axes at q = 0 with every constant the kernels read prepared (ik/axes.hpp's
// Chain: mark_wrists, prepare_wrist_2_3), and the same arm read from the end. The plan is
// immutable once built: no kernel re-derives it per call.
//
// Where the robot is near a family but not on it (a calibrated arm: axes a fraction of a
// degree off parallel, a wrist centre a fraction of a millimetre off its axes), the arm the
// kernel solves is the ideal one (the axes projected onto the family's pattern) and `polish`
// is set: each candidate is then a start for Newton's method on the robot's own chain
// (polish.hpp), which the FK check judges like every closed form's answer.
#pragma once

#include "ik_geometric.hpp"

namespace dhk {

struct IkPlan {
  long family;    // FAMILY_TABLE's code
  Chain C, R;     // the arm the kernel solves; R: read from the end (reversed_chain)
  bool polish;    // C is the ideal arm of a robot near the family: polish its candidates
};

// The plan of the model's own axes (chain_of), or, with `ideal`, of those n axes: directions
// h (n, 3), points r (n, 3), the end frame E (4, 4) at q = 0.
inline void plan_of_axes(IkPlan& P, long n, const double* h, const double* r,
                         const bool* prismatic, const double* E) {
  Chain& C = P.C;
  C.n = n;
  for (long i = 0; i < n; ++i) {
    C.h[i] = {h[3 * i], h[3 * i + 1], h[3 * i + 2]};
    C.r[i] = {r[3 * i], r[3 * i + 1], r[3 * i + 2]};
    C.prismatic[i] = prismatic[i];
  }
  std::copy(E, E + 16, C.M);
  C.reach = POLISH_REACH;
  prepare_chain(C);
  reversed_chain(C, P.R);
  P.polish = true;
}

inline void plan_of_model(IkPlan& P, const Model& M) {
  chain_of(M, P.C);
  reversed_chain(P.C, P.R);
  P.polish = false;
}

}  // namespace dhk
