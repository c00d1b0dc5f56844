// The axis-form closed forms: the chain as joint axes (ik/axes.hpp), the subproblems
// (ik/subproblems.hpp), the spherical wrist (ik/wrist.hpp) and one file per family
// (ik/family/), each kernel returning raw candidates that ik_analytic.hpp's solutions()
// checks with FK like every closed form.
#pragma once

#include "ik/family/cartesian.hpp"
#include "ik/family/cylindrical.hpp"
#include "ik/family/planar.hpp"
#include "ik/family/scara.hpp"
#include "ik/family/three_parallel.hpp"
#include "ik/family/wrist_1_2_intersecting.hpp"
#include "ik/family/wrist_2_3_parallel.hpp"
#include "ik/family/wrist_general.hpp"
