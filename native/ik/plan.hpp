// A robot's closed form as dh_kinematics.ik.route builds it once: the arm its kernel solves,
// as joint axes at q = 0 with every constant its family's kernel reads prepared (ik/axes.hpp's
// Chain; the family's prepare, families.hpp), or the same arm read from the end for a family
// that solves it so. The plan is
// immutable once built: no kernel re-derives it per call.
//
// Where the robot is near a family but not on it (a calibrated arm: axes a fraction of a
// degree off parallel, a wrist centre a fraction of a millimetre off its axes), the arm the
// kernel solves is the ideal one (the axes projected onto the family's pattern) and `polish`
// is set: each candidate is then a start for Newton's method on the robot's own chain
// (polish.hpp), which the FK check judges like every closed form's answer.
#pragma once

#include "ik/families.hpp"

namespace dhk {

struct IkPlan {
  long family;    // FAMILY_TABLE's code
  Chain C, R;     // the arm; R: read from the end (reversed_chain), for a family that solves it
  bool polish;    // C is the ideal arm of a robot near the family: polish its candidates
};

// P.C (its end frame and axes set) and P.R prepared for P's family.
inline void prepare_plan(IkPlan& P) {
  const FamilyRow& F = family_kernel(P.family);
  if (!F.reversed) {
    F.prepare(P.C);
    return;
  }
  reversed_chain(P.C, P.R);
  F.prepare(P.R);
}

// The plan of the model's own axes (chain_of), or, with `ideal`, of those n axes: directions
// h (n, 3), points r (n, 3), the end frame E (4, 4) at q = 0. P.family is set.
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
  prepare_plan(P);
  P.polish = true;
}

inline void plan_of_model(IkPlan& P, const Model& M) {
  chain_of(M, P.C);
  prepare_plan(P);
  P.polish = false;
}

}  // namespace dhk
