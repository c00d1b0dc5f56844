// The closed-form families, one row each: what a plan (dh_kinematics.ik.route) names and
// recognizes, the extension exports (FAMILIES), and each family's kernel (ik/family/, one
// file each): what it prepares of a chain, its one-target and four-target entry points.
#pragma once

#include <cstring>

#include "ik/family/cartesian.hpp"
#include "ik/family/cylindrical.hpp"
#include "ik/family/planar.hpp"
#include "ik/family/scara.hpp"
#include "ik/family/three_parallel.hpp"
#include "ik/family/wrist_1_2_intersecting.hpp"
#include "ik/family/wrist_2_3_parallel.hpp"
#include "ik/family/wrist_general.hpp"

namespace dhk {

// The closed forms, one row each, tried in this order (dh_kinematics.ik.route; a row's code is
// its place, from 1). A row is all a family is beyond its kernel's file:
// - its name, and its joints' kinds (R, P, or ? for either);
// - its conditions: what the joint axes at q = 0 must be for its kernel to be exact, for any
//   convention, signs and offsets of the table (axes from 1; dh_kinematics.ik.families reads
//   them, and `dh-kinematics check` prints the first one an arm misses):
//     parallel A B ...     the axes parallel;          not_parallel A B   not parallel;
//     meet A B             the two lines meet;         meet A B C         through one point;
//     across A B           B at right angles to A;     independent A B C  directions independent;
//     off K at P: what     a revolute axis K misses the point P (else turning it cannot move
//                          P): `A B` where axes A and B meet, `A` axis A's point, `end` the
//                          end frame's origin; checked once the conditions before it hold;
// - whether it takes an arm near its conditions (a calibrated arm: its parallel and meeting
//   groups projected, the answers polished on the arm's own chain, ik/polish.hpp);
// - its kernel (ik/family/): what it prepares of a chain (once per plan; per call for a chain
//   with a joint held), its one-target entry point, its four-target one (a kernel written for
//   lanes; else none), and whether it solves the chain read from the end.
// The extension exports the table as FAMILIES.
using OneTarget = long (*)(const Chain&, const Motion&, const double*, double*);
using FourTargets = void (*)(const Chain&, const Chain&, bool, const double* const[4],
                             const double* const[4], double* const[4], long*);
inline void prepare_nothing(Chain&) {}
struct FamilyRow {
  const char *name, *kinds, *conditions;
  bool near;
  void (*prepare)(Chain&);
  OneTarget one;
  FourTargets four;
  bool reversed;
};
inline const FamilyRow FAMILY_TABLE[] = {
    {"planar_2r", "RR", "parallel 1 2; off 1 at 2: axis 2; off 2 at end: end point", false,
     prepare_planar, planar, planar_four, false},
    {"planar_3r", "RRR", "parallel 1 2 3; off 1 at 2: axis 2; off 2 at 3: wrist point", false,
     prepare_planar, planar, planar_four, false},
    {"wrist_2_3_parallel", "RRRRRR",
     "not_parallel 1 2; parallel 2 3; meet 4 5 6; off 3 at 4 5: wrist centre", true,
     prepare_wrist_2_3_parallel, wrist_2_3_parallel, wrist_2_3_parallel_four, false},
    {"wrist_1_2_intersecting", "RR?RRR",
     "meet 1 2; meet 4 5 6; off 3 at 1 2: shoulder point (axes 1 and 2)", true,
     prepare_wrist_1_2_intersecting, wrist_1_2_intersecting, wrist_1_2_intersecting_four,
     false},
    {"three_parallel", "RRRRRR",
     "not_parallel 1 2; parallel 2 3 4; not_parallel 2 5; meet 5 6; off 3 at 4: axis 4", true,
     prepare_three_parallel, three_parallel, three_parallel_four, false},
    // read from the end: wrist_2_3_parallel's and wrist_1_2_intersecting's arms
    {"base_wrist_4_5_parallel", "RRRRRR",
     "meet 1 2 3; parallel 4 5; not_parallel 5 6; off 4 at 1 2: meeting point of axes 1, 2, 3",
     true, prepare_wrist_2_3_parallel, wrist_2_3_parallel, wrist_2_3_parallel_four, true},
    {"base_wrist_5_6_intersecting", "RRR?RR",
     "meet 1 2 3; meet 5 6; off 4 at 5 6: meeting point of axes 5 and 6", true,
     prepare_wrist_1_2_intersecting, wrist_1_2_intersecting, wrist_1_2_intersecting_four, true},
    // Pieper's general case last among the 6R wrists: its root search costs more
    {"wrist_general", "RRRRRR", "not_parallel 1 2; meet 4 5 6; off 3 at 4 5: wrist centre",
     true, mark_wrists, wrist_general, nullptr, false},
    {"scara", "RRPR", "parallel 1 2 3 4", false, prepare_nothing, scara, nullptr, false},
    {"cylindrical", "RPP", "parallel 1 2; across 1 3", false, prepare_nothing, cylindrical,
     nullptr, false},
    {"cartesian", "PPP", "independent 1 2 3", false, prepare_nothing, cartesian, nullptr,
     false},
};
constexpr long FAMILY_COUNT = sizeof(FAMILY_TABLE) / sizeof(FAMILY_TABLE[0]);

// A plan's kernel: its family and the plan's prepared arm (ik/plan.hpp), or none (the
// model's own chain, or with a joint held, made per call).
struct IkPlan;
struct Kernel {
  long family;
  const IkPlan* plan = nullptr;
};

// The joints family `kind` solves, or -1 for an unknown code.
inline long family_joints(long kind) {
  return kind >= 1 && kind <= FAMILY_COUNT
             ? static_cast<long>(std::strlen(FAMILY_TABLE[kind - 1].kinds)) : -1;
}

// Family `kind`'s row (kind a known code: family_joints(kind) > 0).
inline const FamilyRow& family_kernel(long kind) { return FAMILY_TABLE[kind - 1]; }

}  // namespace dhk
