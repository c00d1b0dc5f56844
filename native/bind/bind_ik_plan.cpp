// The closed forms' plan (ik/plan.hpp): a capsule dh_kinematics.ik.route builds once per robot
// and every closed-form entry point takes in its form (bind_ik.cpp's Form).
#include "bind/args.hpp"
#include "bind/ik_plan.hpp"
#include "ik/families.hpp"

namespace dhk {
namespace bind {

const char* const IK_PLAN = "dh_kinematics.IkPlan";

const IkPlan* ik_plan_of(PyObject* o, const char* fn) {
  return box_of<IkPlan>(o, IK_PLAN, fn, "plan: expected an ik_plan() capsule");
}

namespace {

void ik_plan_free(PyObject* capsule) {
  delete static_cast<IkPlan*>(PyCapsule_GetPointer(capsule, IK_PLAN));
}

// ik_plan(kind, packed, n, axes): the plan of family `kind` for the model of n joints: its own
// axes (axes None), or the ideal arm axes = (h (n, 3), r (n, 3), E (4, 4)) whose candidates are
// polished on the model's chain.
PyObject* py_ik_plan(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "ik_plan";
  int64_t kind, n;
  Arr packed, h, r, E;
  Model M;
  if (!nargs_is(fn, nargs, 4) || !take_int(args[0], fn, "kind", kind) ||
      !take_int(args[2], fn, "n", n))
    return nullptr;
  if (n < 1 || n > MAX_AXES - 1 || family_joints(kind) != n)
    return PyErr_Format(PyExc_ValueError, "%s: family code %lld does not solve %lld joints",
                        fn, static_cast<long long>(kind), static_cast<long long>(n));
  if (!take_model(args[1], n, fn, packed, M)) return nullptr;
  auto* P = new IkPlan();
  P->family = kind;
  if (args[3] == Py_None) {
    plan_of_model(*P, M);
  } else {
    PyObject* items[3];
    if (!take_items(args[3], 3, fn, "axes", items) ||
        !take_f64(items[0], {n, 3}, fn, "h", h) || !take_f64(items[1], {n, 3}, fn, "r", r) ||
        !take_f64(items[2], {4, 4}, fn, "E", E)) {
      delete P;
      return nullptr;
    }
    if (first_bad(h.d(), 3 * n) >= 0 || first_bad(r.d(), 3 * n) >= 0 ||
        first_bad(E.d(), 16) >= 0) {
      delete P;
      return PyErr_Format(PyExc_ValueError, "%s: axes: not finite", fn);
    }
    bool prismatic[MAX_AXES];
    for (long i = 0; i < n; ++i) prismatic[i] = M.prismatic(i);
    plan_of_axes(*P, n, h.d(), r.d(), prismatic, E.d());
  }
  PyObject* c = PyCapsule_New(P, IK_PLAN, ik_plan_free);
  if (!c) delete P;
  return c;
}

}  // namespace

PyMethodDef ik_plan_methods[] = {
    FAST(ik_plan, "(kind, packed, n, axes None or (h (n, 3), r (n, 3), E (4, 4))) -> the "
                  "closed form's plan (a capsule)"),
    {nullptr, nullptr, 0, nullptr}};

}  // namespace bind
}  // namespace dhk
