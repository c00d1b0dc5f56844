// The closed-form families, one row each: what a plan (dh_kinematics.ik.route) names, the
// extension exports (FAMILIES), and each family's kernel (ik/family/, one file each): what it
// prepares of a chain, its one-target and four-target entry points.
#pragma once

#include "ik/family/cartesian.hpp"
#include "ik/family/cylindrical.hpp"
#include "ik/family/planar.hpp"
#include "ik/family/scara.hpp"
#include "ik/family/three_parallel.hpp"
#include "ik/family/wrist_1_2_intersecting.hpp"
#include "ik/family/wrist_2_3_parallel.hpp"
#include "ik/family/wrist_general.hpp"

namespace dhk {

// The closed forms, one row each: the name dh_kinematics.ik.families gives its recognizer,
// the code the plan carries and the joints the kernel reads (all axis-form kernels of
// ik/family/, on the joint axes at q = 0). The extension exports the table as FAMILIES.
enum Family : long { PLANAR_2R = 1, PLANAR_3R = 2, WRIST_2_3_PARALLEL = 3,
                     WRIST_1_2_INTERSECTING = 4, THREE_PARALLEL = 5, SCARA = 6, CYLINDRICAL = 7,
                     CARTESIAN = 8, BASE_WRIST_4_5_PARALLEL = 9,
                     BASE_WRIST_5_6_INTERSECTING = 10, WRIST_GENERAL = 11 };
struct FamilyRow {
  const char* name;
  long code, joints;
};
constexpr FamilyRow FAMILY_TABLE[] = {
    {"planar_2r", PLANAR_2R, 2},
    {"planar_3r", PLANAR_3R, 3},
    {"wrist_2_3_parallel", WRIST_2_3_PARALLEL, 6},
    {"wrist_1_2_intersecting", WRIST_1_2_INTERSECTING, 6},
    {"three_parallel", THREE_PARALLEL, 6},
    {"scara", SCARA, 4},
    {"cylindrical", CYLINDRICAL, 3},
    {"cartesian", CARTESIAN, 3},
    {"base_wrist_4_5_parallel", BASE_WRIST_4_5_PARALLEL, 6},
    {"base_wrist_5_6_intersecting", BASE_WRIST_5_6_INTERSECTING, 6},
    {"wrist_general", WRIST_GENERAL, 6},
};
constexpr long FAMILY_COUNT = sizeof(FAMILY_TABLE) / sizeof(FAMILY_TABLE[0]);
constexpr bool codes_are_rows() {   // row k - 1 has code k: family_joints indexes by code
  for (long i = 0; i < FAMILY_COUNT; ++i)
    if (FAMILY_TABLE[i].code != i + 1) return false;
  return true;
}
static_assert(codes_are_rows(), "FAMILY_TABLE: the codes are 1..FAMILY_COUNT in order");

// Each family's kernel, in FAMILY_TABLE's order: what it prepares of a chain (once per plan;
// per call for a chain with a joint held), its one-target entry point, its four-target one
// (a kernel written for lanes; else none) and whether it solves the chain read from the end.
using OneTarget = long (*)(const Chain&, const Motion&, const double*, double*);
using FourTargets = void (*)(const Chain&, const Chain&, bool, const double* const[4],
                             const double* const[4], double* const[4], long*);
struct FamilyKernel {
  void (*prepare)(Chain&);
  OneTarget one;
  FourTargets four;
  bool reversed;
};
inline void prepare_nothing(Chain&) {}
inline const FamilyKernel FAMILY_KERNELS[] = {
    {prepare_planar, planar, planar_four, false},                                    // planar_2r
    {prepare_planar, planar, planar_four, false},                                    // planar_3r
    {prepare_wrist_2_3_parallel, wrist_2_3_parallel, wrist_2_3_parallel_four, false},
    {prepare_wrist_1_2_intersecting, wrist_1_2_intersecting, wrist_1_2_intersecting_four,
     false},
    {prepare_three_parallel, three_parallel, three_parallel_four, false},
    {prepare_nothing, scara, nullptr, false},
    {prepare_nothing, cylindrical, nullptr, false},
    {prepare_nothing, cartesian, nullptr, false},
    {prepare_wrist_2_3_parallel, wrist_2_3_parallel, wrist_2_3_parallel_four, true},   // 4 || 5
    {prepare_wrist_1_2_intersecting, wrist_1_2_intersecting, wrist_1_2_intersecting_four,
     true},                                                                          // 5, 6 meet
    {mark_wrists, wrist_general, nullptr, false},
};
static_assert(sizeof(FAMILY_KERNELS) / sizeof(FAMILY_KERNELS[0]) == FAMILY_COUNT,
              "FAMILY_KERNELS: one row per family of FAMILY_TABLE");

// A plan's kernel: its family and the plan's prepared arm (ik/plan.hpp), or none (the
// model's own chain, or with a joint held, made per call).
struct IkPlan;
struct Kernel {
  long family;
  const IkPlan* plan = nullptr;
};

// The joints family `kind` solves, or -1 for an unknown code.
inline long family_joints(long kind) {
  return kind >= 1 && kind <= FAMILY_COUNT ? FAMILY_TABLE[kind - 1].joints : -1;
}

// Family `kind`'s kernel (kind a known code: family_joints(kind) > 0).
inline const FamilyKernel& family_kernel(long kind) { return FAMILY_KERNELS[kind - 1]; }

}  // namespace dhk
