// The binding's shared argument parsing: every entry point checks its arguments (count, dtype,
// shape, and the sizes the kernels will index with) and raises TypeError / ValueError naming
// the function and the argument, so that no call from Python can read or write out of bounds.
// Arrays are used in place when they are C-contiguous, aligned, native-endian and of the right
// dtype, otherwise converted (numpy's safe casting: a float array for an int argument is
// refused). Batch entry points release the GIL (NoGil) and split large batches over threads
// (parallel.hpp). One bind_<area>.cpp per area includes this; module.cpp defines the NumPy API
// table they share.
#pragma once

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#define PY_ARRAY_UNIQUE_SYMBOL dhk_numpy_api
#ifndef DHK_MODULE_TU
#define NO_IMPORT_ARRAY
#endif
#include <numpy/arrayobject.h>

#include <array>
#include <initializer_list>
#include <string>
#include <vector>

#include "chain.hpp"
#include "parallel.hpp"

namespace dhk {
namespace bind {

// Batches below these sizes run on the calling thread: waking a worker costs more than it
// saves (crossover measured on 2 cores: about 500 FK configurations).
constexpr long TRANSFORM_MIN_PARALLEL = 4096;
constexpr long CHAIN_MIN_PARALLEL = 512;
constexpr long IK_MIN_PARALLEL = 4;

// An owned reference to a C-contiguous, aligned, native-endian array.
struct Arr {
  PyArrayObject* a = nullptr;
  Arr() = default;
  Arr(const Arr&) = delete;
  Arr& operator=(const Arr&) = delete;
  ~Arr() { Py_XDECREF(a); }
  double* d() const { return static_cast<double*>(PyArray_DATA(a)); }
  int64_t* i64() const { return static_cast<int64_t*>(PyArray_DATA(a)); }
  uint8_t* u8() const { return static_cast<uint8_t*>(PyArray_DATA(a)); }
  bool* b() const { return static_cast<bool*>(PyArray_DATA(a)); }
  long dim(int i) const { return static_cast<long>(PyArray_DIM(a, i)); }
  int ndim() const { return PyArray_NDIM(a); }
  long size() const { return static_cast<long>(PyArray_SIZE(a)); }
  PyObject* release() {
    PyObject* o = reinterpret_cast<PyObject*>(a);
    a = nullptr;
    return o;
  }
};

// Re-raise the current TypeError / ValueError with "fn: name: " in front of its message
// (others, MemoryError among them, pass unchanged).
inline void prefix_error(const char* fn, const char* name) {
  PyObject *type, *value, *tb;
  PyErr_Fetch(&type, &value, &tb);
  if (type != PyExc_TypeError && type != PyExc_ValueError) {
    PyErr_Restore(type, value, tb);
    return;
  }
  PyErr_NormalizeException(&type, &value, &tb);
  PyObject* msg = value ? PyObject_Str(value) : nullptr;
  if (msg) PyErr_Format(type ? type : PyExc_TypeError, "%s: %s: %U", fn, name, msg);
  else PyErr_Format(PyExc_TypeError, "%s: %s: invalid argument", fn, name);
  Py_XDECREF(msg);
  Py_XDECREF(type);
  Py_XDECREF(value);
  Py_XDECREF(tb);
}

inline std::string shape_text(const long* dims, int nd) {
  std::string s = "(";
  for (int i = 0; i < nd; ++i) {
    if (i) s += ", ";
    s += dims[i] < 0 ? std::string("N") : std::to_string(dims[i]);
  }
  return s + (nd == 1 ? ",)" : ")");
}

// Take o as an array of dtype typenum, of any shape.
inline bool convert(PyObject* o, int typenum, const char* fn, const char* name, Arr& out) {
  if (PyArray_Check(o)) {
    auto* a = reinterpret_cast<PyArrayObject*>(o);
    if (PyArray_TYPE(a) == typenum && PyArray_ISCARRAY_RO(a) && PyArray_ISNOTSWAPPED(a)) {
      Py_INCREF(o);
      out.a = a;
      return true;
    }
  }
  if (PyComplex_Check(o) || PyArray_IsScalar(o, ComplexFloating)) {   // numpy would warn only
    PyErr_Format(PyExc_TypeError, "%s: %s: expected real numbers, got a complex one", fn, name);
    return false;
  }
  out.a = reinterpret_cast<PyArrayObject*>(PyArray_FROM_OTF(o, typenum, NPY_ARRAY_IN_ARRAY));
  if (!out.a) prefix_error(fn, name);
  return out.a != nullptr;
}

// Take o as an array of dtype typenum whose shape matches want (-1: any extent there).
inline bool take(PyObject* o, int typenum, std::initializer_list<long> want, const char* fn,
                 const char* name, Arr& out) {
  if (!convert(o, typenum, fn, name, out)) return false;
  int nd = static_cast<int>(want.size());
  bool ok = out.ndim() == nd;
  for (int i = 0; ok && i < nd; ++i) {
    long w = want.begin()[i];
    ok = w < 0 || out.dim(i) == w;
  }
  if (!ok) {
    std::vector<long> got(out.ndim());
    for (int i = 0; i < out.ndim(); ++i) got[i] = out.dim(i);
    PyErr_Format(PyExc_ValueError, "%s: %s: expected shape %s, got %s", fn, name,
                 shape_text(want.begin(), nd).c_str(), shape_text(got.data(), out.ndim()).c_str());
    return false;
  }
  return true;
}

inline bool take_f64(PyObject* o, std::initializer_list<long> want, const char* fn,
                     const char* name, Arr& out) {
  return take(o, NPY_DOUBLE, want, fn, name, out);
}

inline bool take_double(PyObject* o, const char* fn, const char* name, double& v) {
  if (PyComplex_Check(o) || PyArray_IsScalar(o, ComplexFloating) ||
      (PyArray_Check(o) && PyArray_ISCOMPLEX(reinterpret_cast<PyArrayObject*>(o)))) {
    PyErr_Format(PyExc_TypeError, "%s: %s: expected a real number, got a complex one", fn, name);
    return false;
  }
  v = PyFloat_AsDouble(o);
  if (v == -1.0 && PyErr_Occurred()) {
    prefix_error(fn, name);
    return false;
  }
  return true;
}

inline bool take_bool(PyObject* o, const char* fn, const char* name, bool& v) {
  if (PyArray_Check(o) && PyArray_SIZE(reinterpret_cast<PyArrayObject*>(o)) != 1) {
    PyErr_Format(PyExc_TypeError, "%s: %s: expected one truth value, got an array", fn, name);
    return false;
  }
  int r = PyObject_IsTrue(o);
  if (r < 0) {
    prefix_error(fn, name);
    return false;
  }
  v = r != 0;
  return true;
}

inline bool take_int(PyObject* o, const char* fn, const char* name, int64_t& v) {
  long long r = PyLong_AsLongLong(o);
  if (r == -1 && PyErr_Occurred()) {
    prefix_error(fn, name);
    return false;
  }
  v = r;
  return true;
}

// The n items of a tuple argument (an options object: a NamedTuple's fields), borrowed.
inline bool take_items(PyObject* o, Py_ssize_t n, const char* fn, const char* name,
                       PyObject** items) {
  if (!PyTuple_Check(o) || PyTuple_GET_SIZE(o) != n) {
    PyErr_Format(PyExc_TypeError, "%s: %s: expected a tuple of %zd fields", fn, name, n);
    return false;
  }
  for (Py_ssize_t i = 0; i < n; ++i) items[i] = PyTuple_GET_ITEM(o, i);
  return true;
}

inline bool nargs_is(const char* fn, Py_ssize_t nargs, Py_ssize_t want) {
  if (nargs == want) return true;
  PyErr_Format(PyExc_TypeError, "%s() takes %zd arguments (%zd given)", fn, want, nargs);
  return false;
}

// The model of a packed table for n joints; ValueError if the pack does not have that size.
inline bool take_model(PyObject* o, long n, const char* fn, Arr& packed, Model& M) {
  if (!take_f64(o, {-1}, fn, "packed", packed)) return false;
  if (packed.size() != pack_size(n)) {
    PyErr_Format(PyExc_ValueError,
                 "%s: packed: expected %ld values (6 n + 18) for n = %ld joints, got %ld", fn,
                 pack_size(n), n, packed.size());
    return false;
  }
  M = unpack(n, packed.d());
  return true;
}

// The box of capsule o of kind `name`; TypeError "fn: expected" for anything else.
template <class Box>
Box* box_of(PyObject* o, const char* name, const char* fn, const char* expected) {
  auto* box = static_cast<Box*>(PyCapsule_GetPointer(o, name));
  if (!box) {
    PyErr_Clear();
    PyErr_Format(PyExc_TypeError, "%s: %s", fn, expected);
  }
  return box;
}

inline bool new_array(std::initializer_list<npy_intp> dims, int typenum, Arr& out) {
  out.a = reinterpret_cast<PyArrayObject*>(
      PyArray_SimpleNew(static_cast<int>(dims.size()), const_cast<npy_intp*>(dims.begin()),
                        typenum));
  return out.a != nullptr;
}

inline PyObject* tuple_of(std::initializer_list<PyObject*> items) {   // steals the items
  PyObject* t = PyTuple_New(static_cast<Py_ssize_t>(items.size()));
  Py_ssize_t i = 0;
  for (PyObject* o : items) {
    if (!o || !t) {
      for (PyObject* p : items) Py_XDECREF(p);
      Py_XDECREF(t);
      return nullptr;
    }
  }
  for (PyObject* o : items) PyTuple_SET_ITEM(t, i++, o);
  return t;
}

// Releases the GIL for its lifetime when asked to.
class NoGil {
 public:
  explicit NoGil(bool release) : state_(release ? PyEval_SaveThread() : nullptr) {}
  ~NoGil() {
    if (state_) PyEval_RestoreThread(state_);
  }
  NoGil(const NoGil&) = delete;
  NoGil& operator=(const NoGil&) = delete;

 private:
  PyThreadState* state_;
};

inline PyObject* out_of_memory(const char* fn) {
  return PyErr_Format(PyExc_MemoryError, "%s: out of memory for the worker threads' scratch",
                      fn);
}

#define FAST(name, doc) \
  { #name, reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)(void)>(py_##name)), \
    METH_FASTCALL, doc }

// Each area's functions (bind_<area>.cpp) and its constants, added to the module by module.cpp.
extern PyMethodDef transforms_methods[], chain_methods[], stream_methods[], stream_loop_methods[],
    ik_methods[], ik_numeric_methods[], ik_plan_methods[], collision_methods[];
int add_chain_constants(PyObject* m);
int add_stream_constants(PyObject* m);
int add_stream_loop_constants(PyObject* m);
int add_ik_constants(PyObject* m);

}  // namespace bind
}  // namespace dhk
