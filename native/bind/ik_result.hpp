// The base type of dh_kinematics.ik.IKResult: nine attributes in a C struct, so that the
// closed form's one call (solve in bind/bind_ik.cpp) returns a finished result without running
// Python code (a Python __init__ costs about as much as a closed-form solve's checks).
// dh_kinematics.ik.result subclasses it (properties, repr, pickling) and registers the
// subclass and the two statuses solve() uses with set_ik_result.
#pragma once

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h>

#include <cstddef>

namespace dhk {

struct IKResultObject {
  PyObject_HEAD
  PyObject *status, *q, *position_error, *orientation_error, *message, *solutions,
      *within_limits, *iterations, *solver;
};

// Its fields in order, for the loops below.
inline PyObject** ik_result_fields(IKResultObject* r) { return &r->status; }
constexpr int IK_RESULT_FIELDS = 9;

inline int ik_result_traverse(PyObject* self, visitproc visit, void* arg) {
  PyObject** f = ik_result_fields(reinterpret_cast<IKResultObject*>(self));
  for (int i = 0; i < IK_RESULT_FIELDS; ++i) Py_VISIT(f[i]);
  return 0;
}

inline int ik_result_clear(PyObject* self) {
  PyObject** f = ik_result_fields(reinterpret_cast<IKResultObject*>(self));
  for (int i = 0; i < IK_RESULT_FIELDS; ++i) Py_CLEAR(f[i]);
  return 0;
}

// (A Python subclass's instances come here through subtype_dealloc, which releases their
// heap type itself, since this base is static.)
inline void ik_result_dealloc(PyObject* self) {
  PyObject_GC_UnTrack(self);
  ik_result_clear(self);
  Py_TYPE(self)->tp_free(self);
}

// IKResult(status, q, position_error, orientation_error, message='', solutions=(),
//          within_limits=None, iterations=0, solver=''); within_limits None is a new [].
inline int ik_result_init(PyObject* self, PyObject* args, PyObject* kwargs) {
  static const char* names[] = {"status", "q", "position_error", "orientation_error",
                                "message", "solutions", "within_limits", "iterations",
                                "solver", nullptr};
  PyObject* v[IK_RESULT_FIELDS] = {nullptr, nullptr, nullptr, nullptr, nullptr,
                                   nullptr, Py_None, nullptr, nullptr};
  if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOOO|OOOOO:IKResult",
                                   const_cast<char**>(names), &v[0], &v[1], &v[2], &v[3],
                                   &v[4], &v[5], &v[6], &v[7], &v[8]))
    return -1;
  PyObject* own[IK_RESULT_FIELDS];
  for (int i = 0; i < IK_RESULT_FIELDS; ++i) {
    own[i] = v[i];
    Py_XINCREF(own[i]);
  }
  if (!own[4]) own[4] = PyUnicode_FromString("");
  if (!own[5]) own[5] = PyTuple_New(0);
  if (own[6] == Py_None) {
    Py_DECREF(own[6]);
    own[6] = PyList_New(0);
  }
  if (!own[7]) own[7] = PyLong_FromLong(0);
  if (!own[8]) own[8] = PyUnicode_FromString("");
  bool ok = true;
  for (PyObject* o : own) ok = ok && o;
  PyObject** f = ik_result_fields(reinterpret_cast<IKResultObject*>(self));
  for (int i = 0; i < IK_RESULT_FIELDS; ++i) {
    if (!ok) {
      Py_XDECREF(own[i]);
      continue;
    }
    PyObject* old = f[i];
    f[i] = own[i];
    Py_XDECREF(old);
  }
  return ok ? 0 : -1;
}

#define IK_MEMBER(name, field) \
  {const_cast<char*>(name), T_OBJECT_EX, offsetof(IKResultObject, field), 0, nullptr}

inline PyMemberDef ik_result_members[] = {
    IK_MEMBER("status", status),
    IK_MEMBER("q", q),
    IK_MEMBER("position_error", position_error),
    IK_MEMBER("orientation_error", orientation_error),
    IK_MEMBER("message", message),
    IK_MEMBER("_solutions", solutions),
    IK_MEMBER("within_limits", within_limits),
    IK_MEMBER("iterations", iterations),
    IK_MEMBER("solver", solver),
    {nullptr, 0, 0, 0, nullptr}};

#undef IK_MEMBER

inline PyTypeObject ik_result_base_type = [] {
  PyTypeObject t{};                                    // every slot not set here empty
  Py_SET_REFCNT(reinterpret_cast<PyObject*>(&t), 1);  // as PyVarObject_HEAD_INIT would
  t.tp_name = "dh_kinematics._native.IKResultBase";
  t.tp_basicsize = sizeof(IKResultObject);
  t.tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE | Py_TPFLAGS_HAVE_GC;
  t.tp_doc = "The fields of dh_kinematics.ik.IKResult (use that class).";
  t.tp_traverse = ik_result_traverse;
  t.tp_clear = ik_result_clear;
  t.tp_dealloc = ik_result_dealloc;
  t.tp_members = ik_result_members;
  t.tp_init = ik_result_init;
  t.tp_new = PyType_GenericNew;
  return t;
}();

// What set_ik_result registered: the IKResult class and its SUCCESS and JOINT_LIMITS members.
struct IKResultKind {
  PyTypeObject* type = nullptr;
  PyObject *success = nullptr, *joint_limits = nullptr, *solved = nullptr;
};
inline IKResultKind ik_result_kind;

// A new result of the registered class, its fields given (references stolen; on failure all
// are released and nullptr returned).
inline PyObject* new_ik_result(PyObject* const (&fields)[IK_RESULT_FIELDS]) {
  PyTypeObject* type = ik_result_kind.type;
  PyObject* self = nullptr;
  bool ok = type != nullptr;
  for (PyObject* o : fields) ok = ok && o;
  if (ok) self = type->tp_alloc(type, 0);
  if (!self) {
    for (PyObject* o : fields) Py_XDECREF(o);
    if (!type) PyErr_SetString(PyExc_RuntimeError, "IKResult is not registered");
    return nullptr;
  }
  PyObject** f = ik_result_fields(reinterpret_cast<IKResultObject*>(self));
  for (int i = 0; i < IK_RESULT_FIELDS; ++i) f[i] = fields[i];
  return self;
}

}  // namespace dhk
