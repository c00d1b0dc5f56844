// The tolerances, one table for both languages: the kernels use these names, and the
// extension exports the table (TOLERANCES, by the names the Python side uses:
// dh_kinematics.geometry reads it). Each name says what a value below it means.
#pragma once

namespace dhk {

// Lengths this close to zero (metres), points this close to an axis, count as on it; a
// cosine this far past +-1 is rounding, not out of reach (geometry.GEOMETRY_TOL).
constexpr double EPS = 1e-9;
// Round-off allowed where an exact test would reject a reachable pose: a cosine of the law of
// cosines past +-1, a reach just short of an offset, a denominator that is really zero.
constexpr double ROUND_OFF = 1e-12;
// Squared lengths (and squared sines) this small are zero: ROUND_OFF squared, written out.
constexpr double ROUND_OFF_SQ = 1e-24;
// A joint value this far past a limit is at the limit (put on it): the rounding of the kernel
// that found a solution at a joint's end stop (1e-13: some 500 ulp of 1 rad or 1 m).
constexpr double AT_LIMIT = 1e-13;
// Squared norms of a cross product of unit axes (|sin|^2) below this: the axes are parallel
// for a subproblem (SP2), a quadratic's leading coefficient is zero (a sine of 1e-10, squared).
constexpr double SINGULAR_SIN_SQ = 1e-20;
// Pieper's quartic: its derivative's roots only bracket the quartic's, found to this
// (relative); a 2 x 2 determinant below PIEPER_DET has no unique q_2.
constexpr double ROOT_BRACKET = 1e-10;
constexpr double PIEPER_DET = 1e-14;
// |(r13, r23)| below this is ZYZ's singular case (phi = 0), as euler_zyz_from_matrix has it;
// a wrist's sine of q_5 below it is the singular configuration (q_4 taken from the seed).
constexpr double ZYZ_SINGULAR = 1e-15;
// Two solutions within this in every joint (rad or m) are one: a singular configuration's
// repeats.
constexpr double SAME_SOLUTION = 1e-9;
// A polished candidate (ik/polish.hpp) stops here: its end frame this near the target (m, rad;
// the step that reaches it mostly lands at round-off, and the FK of a table read from nearly
// parallel axes, d of tens of metres, has some 1e-14).
constexpr double POLISH_TOL = 5e-13;
// The steps a candidate of the ideal arm may take (two or three reach POLISH_TOL from a
// calibrated arm's; more near a singular configuration), and how many in a row may gain less
// than a tenth before it stops (a branch the real arm does not have at that pose).
constexpr long POLISH_ITERATIONS = 30;
constexpr double POLISH_STALL = 6;
// A candidate whose Newton steps stalled takes at most this many more damped steps.
constexpr long POLISH_SEARCH_ITERATIONS = 15;
// A polished candidate that did not converge is kept only this near its target (m, rad): slow
// steps at a singular configuration, not a near miss of a fold.
constexpr double POLISH_KEEP = 1e-10;
// Where the error of Newton's next step, foretold from the last two (it squares), is below
// this, the polish stops after that step without its FK: the FK check measures the result.
constexpr double POLISH_LAST_STEP = 1e-15;
// An ideal arm's cosine of reach within this of +-1 (ik/subproblems.hpp's cosine()) gives a
// start on each side of its fold: the real arm's fold is within a calibration's error of it.
constexpr double POLISH_REACH = 1e-2;

// -- the recognizers' (dh_kinematics.geometry, .ik.families, the URDF import) --
// Angles within this of 0, +-pi/2, +-pi, lengths within it of 0 (and matrix entries of 0,
// +-1) are written exactly by the URDF import.
constexpr double SNAP_TOL = 1e-13;
// Axes must be at least this far from parallel (sin of their angle), from meeting a point
// (metres), a twist at least this far from 0 or 180 deg, for a closed form to use them.
constexpr double DISTINCT_TOL = 1e-6;
// A robot whose axes are within these of a family's pattern (rad between directions made
// parallel; metres a line moves to meet a point) is near the family: its closed form solves
// the ideal arm and Newton's method polishes each answer on the robot's own (a calibrated
// arm: some 0.1 deg and 1 mm off). 0.5 deg and 5 mm.
constexpr double NEAR_ANGLE = 0.5 * 3.14159265358979323846 / 180.0;
constexpr double NEAR_OFFSET = 5e-3;

// The table the extension exports: (Python name, value).
struct ToleranceRow {
  const char* name;
  double value;
};
constexpr ToleranceRow TOLERANCE_TABLE[] = {
    {"GEOMETRY_TOL", EPS},         {"EXACT_TOL", ROUND_OFF},
    {"SNAP_TOL", SNAP_TOL},        {"DISTINCT_TOL", DISTINCT_TOL},
    {"NEAR_ANGLE", NEAR_ANGLE},    {"NEAR_OFFSET", NEAR_OFFSET},
    {"SAME_SOLUTION", SAME_SOLUTION},
    {"POLISH_TOL", POLISH_TOL},    {"POLISH_KEEP", POLISH_KEEP},
    {"AT_LIMIT", AT_LIMIT},
};

}  // namespace dhk
