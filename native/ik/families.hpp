// The closed-form families, one row each, and the sources a kernel reads the arm from: what
// a plan (dh_kinematics.ik.route) names and the extension exports (FAMILIES, SOURCES).
#pragma once

namespace dhk {

// What a closed-form kernel reads the arm from, chosen by dh_kinematics.ik.route with the
// family: the robot's own DH table, the standard table rebuilt from its axes (the pack's
// canonical model), that table of the chain read from the end (T_0_end^-1; joint i is
// -q_{n+1-i}), or the joint axes themselves (the axis-form kernels of ik/family/).
enum Source : long { OWN_TABLE = 0, REBUILT_TABLE = 1, REVERSED_TABLE = 2, AXES = 3 };
constexpr const char* SOURCE_NAMES[] = {"table", "rebuilt", "reversed", "axes"};
constexpr long SOURCE_COUNT = sizeof(SOURCE_NAMES) / sizeof(SOURCE_NAMES[0]);
constexpr long from(Source s) { return 1L << s; }

// The closed forms, one row each: the name dh_kinematics.ik.families gives its recognizer,
// the code the plan carries, the joints the kernel reads and the sources it solves from.
// The extension exports the table as FAMILIES, the sources by name.
enum Family : long { PLANAR_2R = 1, PLANAR_3R = 2, SPHERICAL_WRIST = 3,
                     WRIST_2_3_PARALLEL = 4, WRIST_1_2_INTERSECTING = 5, THREE_PARALLEL = 6,
                     SCARA = 7, CYLINDRICAL = 8, CARTESIAN = 9, BASE_WRIST_4_5_PARALLEL = 10,
                     BASE_WRIST_5_6_INTERSECTING = 11, WRIST_GENERAL = 12 };
struct FamilyRow {
  const char* name;
  long code, joints, sources;
};
constexpr long TABLES = from(OWN_TABLE) | from(REBUILT_TABLE);
constexpr FamilyRow FAMILY_TABLE[] = {
    {"planar_2r", PLANAR_2R, 2, from(AXES)},
    {"planar_3r", PLANAR_3R, 3, from(AXES)},
    {"spherical_wrist", SPHERICAL_WRIST, 6, TABLES},
    {"wrist_2_3_parallel", WRIST_2_3_PARALLEL, 6, from(AXES)},
    {"wrist_1_2_intersecting", WRIST_1_2_INTERSECTING, 6, from(AXES) | from(REBUILT_TABLE)},
    {"three_parallel", THREE_PARALLEL, 6, from(AXES)},
    {"scara", SCARA, 4, from(AXES)},
    {"cylindrical", CYLINDRICAL, 3, from(AXES)},
    {"cartesian", CARTESIAN, 3, from(AXES)},
    {"base_wrist_4_5_parallel", BASE_WRIST_4_5_PARALLEL, 6, from(AXES) | from(REVERSED_TABLE)},
    {"base_wrist_5_6_intersecting", BASE_WRIST_5_6_INTERSECTING, 6,
     from(AXES) | from(REVERSED_TABLE)},
    {"wrist_general", WRIST_GENERAL, 6, from(AXES)},
};
constexpr long FAMILY_COUNT = sizeof(FAMILY_TABLE) / sizeof(FAMILY_TABLE[0]);
constexpr bool codes_are_rows() {   // row k - 1 has code k: family_joints indexes by code
  for (long i = 0; i < FAMILY_COUNT; ++i)
    if (FAMILY_TABLE[i].code != i + 1) return false;
  return true;
}
static_assert(codes_are_rows(), "FAMILY_TABLE: the codes are 1..FAMILY_COUNT in order");

// A plan's kernel: its family and the source it solves from (FAMILY_TABLE's).
struct IkPlan;
struct Kernel {
  long family, source;
  const IkPlan* plan = nullptr;   // the plan's prepared arm (ik/plan.hpp), or none: the model's
};

// The joints family `kind` solves, or -1 for an unknown code.
inline long family_joints(long kind) {
  return kind >= 1 && kind <= FAMILY_COUNT ? FAMILY_TABLE[kind - 1].joints : -1;
}

// Whether family `kind` solves from `source` (false for an unknown code or source).
inline bool solves_from(long kind, long source) {
  return family_joints(kind) > 0 && source >= 0 && source < SOURCE_COUNT &&
         (FAMILY_TABLE[kind - 1].sources & (1L << source)) != 0;
}

}  // namespace dhk
