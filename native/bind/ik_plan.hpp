// The plan capsule, shared by bind_ik_plan.cpp (which makes it) and bind_ik.cpp (which reads
// it from a closed form's form).
#pragma once

#include "bind/args.hpp"
#include "ik/plan.hpp"

namespace dhk {
namespace bind {

// The plan in capsule o, or nullptr with TypeError "fn: plan: expected ...".
const IkPlan* ik_plan_of(PyObject* o, const char* fn);

}  // namespace bind
}  // namespace dhk
