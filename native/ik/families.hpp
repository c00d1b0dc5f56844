// The closed-form families, one row each: what a plan (dh_kinematics.ik.route) names and
// the extension exports (FAMILIES).
#pragma once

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

// A plan's kernel: its family and the plan's prepared arm (ik/plan.hpp), or none (a 7-DOF
// arm's chain with a joint held, made per call).
struct IkPlan;
struct Kernel {
  long family;
  const IkPlan* plan = nullptr;
};

// The joints family `kind` solves, or -1 for an unknown code.
inline long family_joints(long kind) {
  return kind >= 1 && kind <= FAMILY_COUNT ? FAMILY_TABLE[kind - 1].joints : -1;
}

}  // namespace dhk
