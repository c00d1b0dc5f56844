// The closed forms' tolerances, one table (the Python side's is dh_kinematics.geometry: EPS is
// its GEOMETRY_TOL, ROUND_OFF its EXACT_TOL). Each name says what a value below it means.
#pragma once

namespace dhk {

// Lengths this close to zero (metres), points this close to an axis, count as on it; a
// cosine this far past +-1 is rounding, not out of reach (geometry.GEOMETRY_TOL).
constexpr double EPS = 1e-9;
// Round-off allowed where an exact test would reject a reachable pose: a cosine of the law of
// cosines past +-1, a reach just short of an offset, a denominator that is really zero.
constexpr double ROUND_OFF = 1e-12;
// A wrist's sin(theta_5) (or an axis pair's |sin|) below this is the singular configuration:
// the free angle is taken from the seed.
constexpr double SINGULAR_SIN = 1e-10;
// |(r13, r23)| below this is ZYZ's singular case (phi = 0), as euler_zyz_from_matrix has it.
constexpr double ZYZ_SINGULAR = 1e-15;
// A general wrist's |(r13, r23)|^2 above this is away from its singular directions: read in
// closed form (nearer them, one target at a time with the general method).
constexpr double FAR_WRIST = 1e-1;
// Two solutions within this in every joint (rad or m) are one: a singular configuration's
// repeats.
constexpr double SAME_SOLUTION = 1e-9;

}  // namespace dhk
