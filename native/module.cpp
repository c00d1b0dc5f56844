// dh_kinematics._native: the compiled kernels' CPython binding (C API + NumPy C API).
//
// Every entry point checks its arguments (count, dtype, shape, and the sizes the kernels will
// index with) and raises TypeError / ValueError naming the function and the argument, so that
// no call from Python can read or write out of bounds. Arrays are used in place when they are
// C-contiguous, aligned, native-endian and of the right dtype, otherwise converted (numpy's
// safe casting: a float array for an int argument is refused). Batch entry points release
// the GIL and split large batches over threads (parallel.hpp). Signatures mirror the Python
// modules that call them: dh_kinematics._kernels, dh_kinematics.ik._kernels,
// dh_kinematics.ik._analytic_kernels, dh_kinematics.transforms._kernels.
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <array>
#include <chrono>
#include <iterator>
#include <string>
#include <vector>

#include "ik_analytic.hpp"
#include "ik_lanes.hpp"
#include "ik_result.hpp"
#include "parallel.hpp"
#include "stream.hpp"

using namespace dhk;

namespace {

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
void prefix_error(const char* fn, const char* name) {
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

std::string shape_text(const long* dims, int nd) {
  std::string s = "(";
  for (int i = 0; i < nd; ++i) {
    if (i) s += ", ";
    s += dims[i] < 0 ? std::string("N") : std::to_string(dims[i]);
  }
  return s + (nd == 1 ? ",)" : ")");
}

// Take o as an array of dtype typenum, of any shape.
bool convert(PyObject* o, int typenum, const char* fn, const char* name, Arr& out) {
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
bool take(PyObject* o, int typenum, std::initializer_list<long> want, const char* fn,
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

bool take_f64(PyObject* o, std::initializer_list<long> want, const char* fn, const char* name,
              Arr& out) {
  return take(o, NPY_DOUBLE, want, fn, name, out);
}

bool take_double(PyObject* o, const char* fn, const char* name, double& v) {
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

bool take_bool(PyObject* o, const char* fn, const char* name, bool& v) {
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

bool take_int(PyObject* o, const char* fn, const char* name, int64_t& v) {
  long long r = PyLong_AsLongLong(o);
  if (r == -1 && PyErr_Occurred()) {
    prefix_error(fn, name);
    return false;
  }
  v = r;
  return true;
}

bool nargs_is(const char* fn, Py_ssize_t nargs, Py_ssize_t want) {
  if (nargs == want) return true;
  PyErr_Format(PyExc_TypeError, "%s() takes %zd arguments (%zd given)", fn, want, nargs);
  return false;
}

// The model of a packed table for n joints; ValueError if the pack does not have that size.
bool take_model(PyObject* o, long n, const char* fn, Arr& packed, Model& M) {
  if (!take_f64(o, {-1}, fn, "packed", packed)) return false;
  bool canon = packed.size() == pack_size(n) + canon_size(n);   // closed-form IK's pack
  if (packed.size() != pack_size(n) && !canon) {
    PyErr_Format(PyExc_ValueError,
                 "%s: packed: expected %ld values (6 n + 18) for n = %ld joints, or %ld with a "
                 "rebuilt DH table, got %ld", fn, pack_size(n), n,
                 pack_size(n) + canon_size(n), packed.size());
    return false;
  }
  M = unpack(n, packed.d());
  if (canon) M.canon = packed.d() + pack_size(n);
  return true;
}

bool new_array(std::initializer_list<npy_intp> dims, int typenum, Arr& out) {
  out.a = reinterpret_cast<PyArrayObject*>(
      PyArray_SimpleNew(static_cast<int>(dims.size()), const_cast<npy_intp*>(dims.begin()),
                        typenum));
  return out.a != nullptr;
}

PyObject* tuple_of(std::initializer_list<PyObject*> items) {   // steals the items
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

PyObject* out_of_memory(const char* fn) {
  return PyErr_Format(PyExc_MemoryError, "%s: out of memory for the worker threads' scratch",
                      fn);
}

// -- transforms: (N, ...) in, ((N, ...) out, index of the first element failing its check) --

template <class F>
PyObject* map_rows(const char* fn, PyObject* x, const char* name, std::array<long, 2> in_shape,
                   int in_nd, std::array<long, 2> out_shape, int out_nd, F elem) {
  Arr a, out;
  bool ok = in_nd == 1 ? take_f64(x, {-1, in_shape[0]}, fn, name, a)
                       : take_f64(x, {-1, in_shape[0], in_shape[1]}, fn, name, a);
  if (!ok) return nullptr;
  long N = a.dim(0);
  long in_size = in_nd == 1 ? in_shape[0] : in_shape[0] * in_shape[1];
  long out_size = out_nd == 1 ? out_shape[0] : out_shape[0] * out_shape[1];
  ok = out_nd == 1 ? new_array({N, out_shape[0]}, NPY_DOUBLE, out)
                   : new_array({N, out_shape[0], out_shape[1]}, NPY_DOUBLE, out);
  if (!ok) return nullptr;
  std::vector<long> bad(MAX_CHUNKS, -1);
  const double* src = a.d();
  double* dst = out.d();
  {
    NoGil nogil(N >= TRANSFORM_MIN_PARALLEL);
    parallel_for(N, TRANSFORM_MIN_PARALLEL, [&](long c, long lo, long hi) {
      for (long k = lo; k < hi; ++k)
        if (!elem(src + k * in_size, dst + k * out_size, k)) {
          bad[c] = k;
          return;
        }
    });
  }
  long first = -1;
  for (long b : bad)
    if (b >= 0) {
      first = b;
      break;
    }
  return tuple_of({out.release(), PyLong_FromLong(first)});
}

bool take_check_tol(PyObject* const* args, const char* fn, bool& check, double& tol) {
  return take_bool(args[1], fn, "check", check) && take_double(args[2], fn, "tol", tol);
}

PyObject* py_quaternion_from_matrix(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "quaternion_from_matrix";
  bool check;
  double tol;
  if (!nargs_is(fn, nargs, 3) || !take_check_tol(args, fn, check, tol)) return nullptr;
  return map_rows(fn, args[0], "R", {3, 3}, 2, {4, 0}, 1, [=](const double* R, double* q, long) {
    if (check && !rotation_ok(m3(R), tol)) return false;
    quaternion_from_matrix(m3(R), q);
    return true;
  });
}

PyObject* py_matrix_from_quaternion(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "matrix_from_quaternion";
  bool check;
  double tol;
  if (!nargs_is(fn, nargs, 3) || !take_check_tol(args, fn, check, tol)) return nullptr;
  return map_rows(fn, args[0], "q", {4, 0}, 1, {3, 3}, 2, [=](const double* q, double* R, long) {
    if (check) {
      if (!all_finite(q, 4)) return false;
      double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (std::fabs(n - 1.0) > tol) return false;
    }
    matrix_from_quaternion(q, w3(R));
    return true;
  });
}

PyObject* py_axis_angle_from_matrix(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "axis_angle_from_matrix";
  bool check;
  double tol;
  if (!nargs_is(fn, nargs, 3) || !take_check_tol(args, fn, check, tol)) return nullptr;
  return map_rows(fn, args[0], "R", {3, 3}, 2, {4, 0}, 1, [=](const double* R, double* o, long) {
    if (check && !rotation_ok(m3(R), tol)) return false;
    axis_angle_from_matrix(m3(R), o);
    return true;
  });
}

PyObject* py_matrix_from_axis_angle(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "matrix_from_axis_angle";
  Arr theta;
  if (!nargs_is(fn, nargs, 2) || !take_f64(args[1], {-1}, fn, "theta", theta)) return nullptr;
  const double* t = theta.d();
  long n_theta = theta.size();
  PyObject* k_obj = args[0];
  {
    Arr k;   // the row count must match theta's before any row is read
    if (!take_f64(k_obj, {-1, 3}, fn, "k", k)) return nullptr;
    if (k.dim(0) != n_theta)
      return PyErr_Format(PyExc_ValueError, "%s: k has %ld rows, theta %ld values", fn,
                          k.dim(0), n_theta);
  }
  return map_rows(fn, k_obj, "k", {3, 0}, 1, {3, 3}, 2, [=](const double* k, double* R, long i) {
    if (!(all_finite(k, 3) && std::isfinite(t[i]))) return false;
    if (t[i] != 0.0 && k[0] * k[0] + k[1] * k[1] + k[2] * k[2] < 1e-24) return false;
    matrix_from_axis_angle(k, t[i], w3(R));
    return true;
  });
}

PyObject* py_euler_zyz_from_matrix(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "euler_zyz_from_matrix";
  bool check;
  double tol, singular_tol;
  if (!nargs_is(fn, nargs, 4) || !take_check_tol(args, fn, check, tol) ||
      !take_double(args[3], fn, "singular_tol", singular_tol))
    return nullptr;
  return map_rows(fn, args[0], "R", {3, 3}, 2, {3, 0}, 1, [=](const double* R, double* o, long) {
    if (check && !rotation_ok(m3(R), tol)) return false;
    euler_zyz_from_matrix(m3(R), singular_tol, o);
    return true;
  });
}

PyObject* py_matrix_from_euler_zyz(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "matrix_from_euler_zyz";
  if (!nargs_is(fn, nargs, 1)) return nullptr;
  return map_rows(fn, args[0], "a", {3, 0}, 1, {3, 3}, 2, [](const double* a, double* R, long) {
    if (!all_finite(a, 3)) return false;
    matrix_from_euler_zyz(a, w3(R));
    return true;
  });
}

PyObject* py_invert_transform(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "invert_transform";
  bool check;
  double tol;
  if (!nargs_is(fn, nargs, 3) || !take_check_tol(args, fn, check, tol)) return nullptr;
  return map_rows(fn, args[0], "T", {4, 4}, 2, {4, 4}, 2, [=](const double* T, double* o, long) {
    if (check && !transform_ok(m4(T), tol)) return false;
    invert_transform(m4(T), w4(o));
    return true;
  });
}

PyObject* py_transform_ok(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "transform_ok";
  Arr T;
  double tol;
  if (!nargs_is(fn, nargs, 2) || !take_f64(args[0], {4, 4}, fn, "T", T) ||
      !take_double(args[1], fn, "tol", tol))
    return nullptr;
  return PyBool_FromLong(transform_ok(m4(T.d()), tol));
}

// Index of the first of T (N, 4, 4) that is not a homogeneous transform within tol, or -1.
PyObject* py_first_bad_transform(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "first_bad_transform";
  Arr T;
  double tol;
  if (!nargs_is(fn, nargs, 2) || !take_f64(args[0], {-1, 4, 4}, fn, "T", T) ||
      !take_double(args[1], fn, "tol", tol))
    return nullptr;
  long N = T.dim(0);
  const double* p = T.d();
  FirstIndex bad(N);
  {
    NoGil nogil(N >= 4 * CHAIN_MIN_PARALLEL);
    parallel_for(N, 4 * CHAIN_MIN_PARALLEL, [&](long c, long lo, long hi) {
      for (long k = lo; k < hi; ++k)
        if (!transform_ok(m4(p + 16 * k), tol)) {
          bad.note(c, k);
          return;
        }
    });
  }
  return PyLong_FromLong(bad.get());
}

// -- chain ---------------------------------------------------------------------------------

PyObject* py_first_bad(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "first_bad";
  Arr q;
  if (!nargs_is(fn, nargs, 1)) return nullptr;
  if (!convert(args[0], NPY_DOUBLE, fn, "q", q)) return nullptr;
  return PyLong_FromLong(first_bad(q.d(), q.size()));
}

PyObject* py_link_transforms(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "link_transforms";
  Arr q, params, out;
  bool modified;
  if (!nargs_is(fn, nargs, 3) || !take_f64(args[0], {-1, -1}, fn, "q", q)) return nullptr;
  long N = q.dim(0), n = q.dim(1);
  if (!take_f64(args[1], {n, ROW_SIZE}, fn, "params", params) ||
      !take_bool(args[2], fn, "modified", modified) || !new_array({N, n, 4, 4}, NPY_DOUBLE, out))
    return nullptr;
  const double *Q = q.d(), *P = params.d();
  double* A = out.d();
  NoGil nogil(N * n >= CHAIN_MIN_PARALLEL);
  parallel_for(N * n, CHAIN_MIN_PARALLEL, [&](long, long lo, long hi) {
    for (long k = lo; k < hi; ++k) dh_matrix(Q[k], P + ROW_SIZE * (k % n), modified, A + 16 * k);
  });
  return out.release();
}

// The model of a packed table whose size gives n (6 n + 18 values).
bool take_packed(PyObject* o, const char* fn, Arr& packed, Model& M) {
  if (!take_f64(o, {-1}, fn, "packed", packed)) return false;
  long rest = packed.size() - PACK_EXTRA;
  if (rest < ROW_SIZE || rest % ROW_SIZE != 0) {
    PyErr_Format(PyExc_ValueError, "%s: packed: %ld values is not 6 n + 18 for any n >= 1", fn,
                 packed.size());
    return false;
  }
  M = unpack(rest / ROW_SIZE, packed.d());
  return true;
}

// q (..., n) of the model as an array; its count of configurations in N. ValueError for
// another last extent or a non-finite value (the caller then finds the joint to name).
bool take_q(PyObject* o, const Model& M, const char* fn, Arr& q, long& N) {
  if (!convert(o, NPY_DOUBLE, fn, "q", q)) return false;
  if (q.ndim() < 1 || q.dim(q.ndim() - 1) != M.n) {
    PyErr_Format(PyExc_ValueError, "%s: q: expected shape (..., %ld)", fn, M.n);
    return false;
  }
  long bad = first_bad(q.d(), q.size());
  if (bad >= 0) {
    PyErr_Format(PyExc_ValueError, "%s: q: flat index %ld is not finite", fn, bad);
    return false;
  }
  N = q.size() / M.n;
  return true;
}

// A new float64 array of shape q.shape[:-1] + tail.
PyObject* new_batch(const Arr& q, std::initializer_list<npy_intp> tail) {
  npy_intp dims[NPY_MAXDIMS];
  int nd = q.ndim() - 1;
  if (nd + static_cast<int>(tail.size()) > NPY_MAXDIMS)
    return PyErr_Format(PyExc_ValueError, "q: too many dimensions (%d)", q.ndim());
  std::copy(PyArray_DIMS(q.a), PyArray_DIMS(q.a) + nd, dims);
  std::copy(tail.begin(), tail.end(), dims + nd);
  return PyArray_SimpleNew(nd + static_cast<int>(tail.size()), dims, NPY_DOUBLE);
}

PyObject* py_forward_kinematics(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "forward_kinematics";
  Arr packed, q, out;
  Model M;
  long N;
  if (!nargs_is(fn, nargs, 2) || !take_packed(args[1], fn, packed, M) ||
      !take_q(args[0], M, fn, q, N))
    return nullptr;
  long m = M.frames();
  out.a = reinterpret_cast<PyArrayObject*>(new_batch(q, {m, 4, 4}));
  if (!out.a) return nullptr;
  const double* Q = q.d();
  double* T = out.d();
  NoGil nogil(N >= CHAIN_MIN_PARALLEL);
  parallel_for(N, CHAIN_MIN_PARALLEL, [&](long, long lo, long hi) {
    for (long k = lo; k < hi; ++k) fk_into(Q + M.n * k, M, T + 16 * m * k);
  });
  return out.release();
}

PyObject* py_jacobian(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "jacobian";
  Arr packed, q, out;
  Model M;
  long N;
  bool in_tool;
  if (!nargs_is(fn, nargs, 3) || !take_packed(args[1], fn, packed, M) ||
      !take_q(args[0], M, fn, q, N) || !take_bool(args[2], fn, "in_tool_frame", in_tool))
    return nullptr;
  long n = M.n;
  out.a = reinterpret_cast<PyArrayObject*>(new_batch(q, {6, n}));
  if (!out.a) return nullptr;
  const double* Q = q.d();
  double* J = out.d();
  bool ok;
  {
    NoGil nogil(N >= CHAIN_MIN_PARALLEL);
    ok = parallel_for(N, CHAIN_MIN_PARALLEL, [&](long, long lo, long hi) {
      std::vector<double> frames(16 * M.frames()), tmp(6 * n);
      for (long k = lo; k < hi; ++k)
        jacobian_of(Q + n * k, M, in_tool, frames.data(), tmp.data(), J + 6 * n * k);
    });
  }
  if (!ok) return out_of_memory(fn);
  return out.release();
}

// q (v,) or a batch Q (N, v): the values of one joint state, or of each of N (in parallel);
// outputs (k + t, 7), (m - 1, 7) or (N, k + t, 7), (N, m - 1, 7). The chain's model (n joints:
// q's first n values) from packed, or None for a tree without a chain (no chain rows, no
// poses); then the tree's t rows (tree_var, tree_kind, tree_motion (t, 5), tree_origin).
PyObject* py_stream_values(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "stream_values";
  Arr q, packed, joint, left, right, tf, poses, tvar, tkind, tmotion, torigin;
  Model M{0, nullptr, false, nullptr, false};
  if (!nargs_is(fn, nargs, 9) || !convert(args[0], NPY_DOUBLE, fn, "q", q)) return nullptr;
  if (q.ndim() != 1 && q.ndim() != 2)
    return PyErr_Format(PyExc_ValueError, "%s: q: expected shape (v,) or (N, v), got %d "
                        "dimensions", fn, q.ndim());
  bool batch = q.ndim() == 2;
  long N = batch ? q.dim(0) : 1, v = q.dim(q.ndim() - 1);
  if (args[1] != Py_None) {
    if (!take_f64(args[1], {-1}, fn, "packed", packed)) return nullptr;
    long n = (packed.size() - pack_size(0)) / ROW_SIZE;
    if (n < 1 || n > v)
      return PyErr_Format(PyExc_ValueError, "%s: packed: %ld values is not a model of 1..%ld "
                          "joints (q has %ld values)", fn, packed.size(), v, v);
    if (!take_model(args[1], n, fn, packed, M)) return nullptr;
  }
  if (!take(args[2], NPY_INT64, {-1}, fn, "tf_joint", joint)) return nullptr;
  long k = joint.dim(0);
  if (!take_f64(args[3], {k, 4, 4}, fn, "tf_left", left) ||
      !take_f64(args[4], {k, 4, 4}, fn, "tf_right", right) ||
      !take(args[5], NPY_INT64, {-1}, fn, "tree_var", tvar))
    return nullptr;
  long t = tvar.dim(0);
  if (!take(args[6], NPY_INT64, {t}, fn, "tree_kind", tkind) ||
      !take_f64(args[7], {t, 5}, fn, "tree_motion", tmotion) ||
      !take_f64(args[8], {t, 4, 4}, fn, "tree_origin", torigin))
    return nullptr;
  for (long r = 0; r < k; ++r)
    if (joint.i64()[r] < 0 || joint.i64()[r] >= M.n)
      return PyErr_Format(PyExc_ValueError, "%s: tf_joint[%ld] = %lld is not a joint index "
                          "0..%ld", fn, r, static_cast<long long>(joint.i64()[r]), M.n - 1);
  for (long r = 0; r < t; ++r) {
    if (tvar.i64()[r] < 0 || tvar.i64()[r] >= v)
      return PyErr_Format(PyExc_ValueError, "%s: tree_var[%ld] = %lld is not a value index "
                          "0..%ld", fn, r, static_cast<long long>(tvar.i64()[r]), v - 1);
    if (tkind.i64()[r] != 0 && tkind.i64()[r] != 1)
      return PyErr_Format(PyExc_ValueError, "%s: tree_kind[%ld] = %lld is not 0 (revolute) "
                          "or 1 (prismatic)", fn, r, static_cast<long long>(tkind.i64()[r]));
  }
  TreeRows rows{t, tvar.i64(), tkind.i64(), tmotion.d(), torigin.d()};
  long m = M.n ? M.frames() - 1 : 0, kt = k + t;
  bool made = batch ? new_array({N, kt, VALUE_COLUMNS}, NPY_DOUBLE, tf) &&
                          new_array({N, m, VALUE_COLUMNS}, NPY_DOUBLE, poses)
                    : new_array({kt, VALUE_COLUMNS}, NPY_DOUBLE, tf) &&
                          new_array({m, VALUE_COLUMNS}, NPY_DOUBLE, poses);
  if (!made) return nullptr;
  const double* Q = q.d();
  double *T = tf.d(), *P = poses.d();
  bool ok;
  {
    NoGil nogil(N >= CHAIN_MIN_PARALLEL);
    ok = parallel_for(N, CHAIN_MIN_PARALLEL, [&](long, long lo, long hi) {
      for (long j = lo; j < hi; ++j)
        stream_values(Q + v * j, M, joint.i64(), k, left.d(), right.d(), rows,
                      T + VALUE_COLUMNS * kt * j, P + VALUE_COLUMNS * m * j);
    });
  }
  if (!ok) return out_of_memory(fn);
  return tuple_of({tf.release(), poses.release()});
}

// -- numerical IK --------------------------------------------------------------------------

PyObject* py_pose_error_batch(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "pose_error_batch";
  Arr T, Tt, e, ep, eo;
  if (!nargs_is(fn, nargs, 2) || !take_f64(args[0], {-1, 4, 4}, fn, "T", T) ||
      !take_f64(args[1], {T.dim(0), 4, 4}, fn, "T_target", Tt))
    return nullptr;
  long N = T.dim(0);
  if (!new_array({N, 6}, NPY_DOUBLE, e) || !new_array({N}, NPY_DOUBLE, ep) ||
      !new_array({N}, NPY_DOUBLE, eo))
    return nullptr;
  {
    NoGil nogil(N >= CHAIN_MIN_PARALLEL);
    parallel_for(N, CHAIN_MIN_PARALLEL, [&](long, long lo, long hi) {
      for (long k = lo; k < hi; ++k)
        pose_error_into(T.d() + 16 * k, Tt.d() + 16 * k, e.d() + 6 * k, ep.d()[k], eo.d()[k]);
    });
  }
  return tuple_of({e.release(), ep.release(), eo.release()});
}

// q, seed, lo, hi of one model: each (n,)
bool take_vectors(PyObject* const* args, std::initializer_list<const char*> names, long n,
                  const char* fn, Arr* out) {
  int i = 0;
  for (const char* name : names) {
    if (!take_f64(args[i], {n}, fn, name, out[i])) return false;
    ++i;
  }
  return true;
}

PyObject* py_end_error(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "end_error";
  Arr q, packed, T;
  Model M;
  if (!nargs_is(fn, nargs, 3) || !take_f64(args[0], {-1}, fn, "q", q) ||
      !take_model(args[1], q.dim(0), fn, packed, M) ||
      !take_f64(args[2], {4, 4}, fn, "T_target", T))
    return nullptr;
  Scratch s(M);
  double ep, eo;
  end_error_into(q.d(), M, T.d(), s, ep, eo);
  return tuple_of({PyFloat_FromDouble(ep), PyFloat_FromDouble(eo)});
}

PyObject* py_solution_score(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "solution_score";
  Arr v[4];
  bool far;
  if (!nargs_is(fn, nargs, 5) || !take_f64(args[0], {-1}, fn, "q", v[0]) ||
      !take_vectors(args + 1, {"seed", "lo", "hi"}, v[0].dim(0), fn, v + 1) ||
      !take_bool(args[4], fn, "farthest_from_limits", far))
    return nullptr;
  return PyFloat_FromDouble(
      solution_score(v[0].d(), v[1].d(), v[2].d(), v[3].d(), v[0].dim(0), far));
}

PyObject* py_wrap_into_limits(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "wrap_into_limits";
  if (!nargs_is(fn, nargs, 5)) return nullptr;
  auto* qa = reinterpret_cast<PyArrayObject*>(args[0]);
  if (!PyArray_Check(args[0]) || PyArray_TYPE(qa) != NPY_DOUBLE || PyArray_NDIM(qa) != 1 ||
      !PyArray_ISCARRAY(qa) || !PyArray_ISNOTSWAPPED(qa))
    return PyErr_Format(PyExc_TypeError, "%s: q: expected a writable C-contiguous float64 "
                        "array of shape (n,) (it is shifted in place)", fn);
  long n = static_cast<long>(PyArray_DIM(qa, 0));
  Arr v[3], packed;
  Model M;
  if (!take_vectors(args + 1, {"seed", "lo", "hi"}, n, fn, v) ||
      !take_model(args[4], n, fn, packed, M))
    return nullptr;
  bool ok = wrap_into_limits(static_cast<double*>(PyArray_DATA(qa)), v[0].d(), v[1].d(),
                             v[2].d(), M);
  return PyBool_FromLong(ok);
}

// The closed forms' own atan2 and sincos (trig.hpp), for their accuracy tests: atan2 of
// y, x (N,) (vector and scalar forms) and sin, cos of x (N,) (vector and scalar forms).
PyObject* py_trig_atan2(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "trig_atan2";
  Arr y, x, v, s;
  if (!nargs_is(fn, nargs, 2) || !take_f64(args[0], {-1}, fn, "y", y)) return nullptr;
  long N = y.dim(0);
  if (!take_f64(args[1], {N}, fn, "x", x) || !new_array({N}, NPY_DOUBLE, v) ||
      !new_array({N}, NPY_DOUBLE, s))
    return nullptr;
  trig::atan2_n(y.d(), x.d(), v.d(), N);
  for (long i = 0; i < N; ++i) s.d()[i] = trig::atan2(y.d()[i], x.d()[i]);
  return tuple_of({v.release(), s.release()});
}

PyObject* py_trig_sincos(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "trig_sincos";
  Arr x, vs, vc, ss, sc;
  if (!nargs_is(fn, nargs, 1) || !take_f64(args[0], {-1}, fn, "x", x)) return nullptr;
  long N = x.dim(0);
  if (!new_array({N}, NPY_DOUBLE, vs) || !new_array({N}, NPY_DOUBLE, vc) ||
      !new_array({N}, NPY_DOUBLE, ss) || !new_array({N}, NPY_DOUBLE, sc))
    return nullptr;
  trig::sincos_n(x.d(), vs.d(), vc.d(), N);
  for (long i = 0; i < N; ++i) trig::sincos(x.d()[i], ss.d()[i], sc.d()[i]);
  return tuple_of({vs.release(), vc.release(), ss.release(), sc.release()});
}

// The arguments lm_solve and lm_batch share after the targets: lo, hi, w, tol_p, tol_o,
// position_only, max_iterations.
struct LmArgs {
  Arr lo, hi, w;
  double tol_p, tol_o;
  bool position_only;
  int64_t max_iterations;
  bool take(PyObject* const* a, long n, const char* fn) {
    return (take_f64(a[0], {n}, fn, "lo", lo) && take_f64(a[1], {n}, fn, "hi", hi) &&
            take_f64(a[2], {6}, fn, "w", w) && take_double(a[3], fn, "tol_p", tol_p) &&
            take_double(a[4], fn, "tol_o", tol_o) &&
            take_bool(a[5], fn, "position_only", position_only) &&
            take_int(a[6], fn, "max_iterations", max_iterations));
  }
};

PyObject* py_lm_solve(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "lm_solve";
  Arr seed, packed, T, q;
  Model M;
  LmArgs a;
  int64_t first, last, rs_base;
  if (!nargs_is(fn, nargs, 13) || !take_f64(args[0], {-1}, fn, "seed", seed) ||
      !take_model(args[1], seed.dim(0), fn, packed, M) ||
      !take_f64(args[2], {4, 4}, fn, "T_target", T) || !a.take(args + 3, M.n, fn) ||
      !take_int(args[10], fn, "first", first) || !take_int(args[11], fn, "last", last) ||
      !take_int(args[12], fn, "rs_base", rs_base) || !new_array({M.n}, NPY_DOUBLE, q))
    return nullptr;
  Solve r;
  try {
    NoGil nogil(true);
    Scratch s(M);
    r = lm_solve(seed.d(), M, T.d(), a.lo.d(), a.hi.d(), a.w.d(), a.tol_p, a.tol_o,
                 a.position_only, a.max_iterations, first, last, rs_base, q.d(), s);
  } catch (const std::bad_alloc&) {
    return PyErr_NoMemory();
  }
  return tuple_of({q.release(), PyFloat_FromDouble(r.ep), PyFloat_FromDouble(r.eo),
                   PyLong_FromLong(r.iterations), PyLong_FromLong(r.next), PyBool_FromLong(r.ok)});
}

PyObject* py_lm_batch(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "lm_batch";
  Arr Q0, packed, T, Q, ep, eo, ok;
  Model M;
  LmArgs a;
  int64_t restarts, seed;
  bool path;
  if (!nargs_is(fn, nargs, 13) || !take_f64(args[0], {-1, -1}, fn, "Q0", Q0) ||
      !take_model(args[1], Q0.dim(1), fn, packed, M) ||
      !take_f64(args[2], {Q0.dim(0), 4, 4}, fn, "T", T) || !a.take(args + 3, M.n, fn) ||
      !take_int(args[10], fn, "restarts", restarts) || !take_int(args[11], fn, "seed", seed) ||
      !take_bool(args[12], fn, "path", path))
    return nullptr;
  long N = Q0.dim(0), n = M.n;
  if (!new_array({N, n}, NPY_DOUBLE, Q) || !new_array({N}, NPY_DOUBLE, ep) ||
      !new_array({N}, NPY_DOUBLE, eo) || !new_array({N}, NPY_BOOL, ok))
    return nullptr;
  const double *q0 = Q0.d(), *Tt = T.d();
  double *q = Q.d(), *e_p = ep.d(), *e_o = eo.d();
  bool* okv = ok.b();
  auto one = [&](long k, const double* start, Scratch& s) {
    Solve r = lm_solve(start, M, Tt + 16 * k, a.lo.d(), a.hi.d(), a.w.d(), a.tol_p, a.tol_o,
                       a.position_only, a.max_iterations, 0, restarts + 1, seed + 1000003 * k,
                       q + n * k, s);
    e_p[k] = r.ep;
    e_o[k] = r.eo;
    okv[k] = r.ok;
  };
  bool done;
  {
    NoGil nogil(true);
    if (path) {   // consecutive poses of one path: one thread, each from the previous answer
      done = parallel_for(N, N + 1, [&](long, long lo, long hi) {
        Scratch s(M);
        for (long k = lo; k < hi; ++k) one(k, k == 0 ? q0 : q + n * (k - 1), s);
      });
    } else {
      done = parallel_for(N, IK_MIN_PARALLEL, [&](long, long lo, long hi) {
        Scratch s(M);
        for (long k = lo; k < hi; ++k) one(k, q0 + n * k, s);
      });
    }
  }
  if (!done) return out_of_memory(fn);
  return tuple_of({Q.release(), ep.release(), eo.release(), ok.release()});
}

// -- closed forms --------------------------------------------------------------------------

bool take_family(PyObject* kind_obj, long n, const char* fn, int64_t& kind, long free) {
  if (!take_int(kind_obj, fn, "kind", kind)) return false;
  long need = family_joints(kind);
  if (need < 0) {
    PyErr_Format(PyExc_ValueError, "%s: unknown analytic family code %lld", fn,
                 static_cast<long long>(kind));
    return false;
  }
  if (free >= 0 && kind < WRIST_2_3_PARALLEL) {
    PyErr_Format(PyExc_ValueError, "%s: family code %lld takes no free joint", fn,
                 static_cast<long long>(kind));
    return false;
  }
  if (n - (free >= 0 ? 1 : 0) != need) {
    PyErr_Format(PyExc_ValueError, "%s: family code %lld solves %ld joints, the model has %ld%s",
                 fn, static_cast<long long>(kind), need, n, free >= 0 ? " (one held)" : "");
    return false;
  }
  return true;
}

// (free_index, free_value) at args[0], args[1]: a joint index of n (or -1, none) and a finite
// value.
bool take_free_pair(PyObject* const* args, long n, const char* fn, long& free, double& v) {
  int64_t f;
  if (!take_int(args[0], fn, "free_index", f) || !take_double(args[1], fn, "free_value", v))
    return false;
  if (f < -1 || f >= n || !std::isfinite(v)) {
    PyErr_Format(PyExc_ValueError, "%s: free joint %lld = %g: not a joint index 0..%ld with a "
                 "finite value", fn, static_cast<long long>(f), v, n - 1);
    return false;
  }
  free = static_cast<long>(f);
  return true;
}

// The optional (free_index, free_value) after a call's fixed arguments: index -1, none.
bool take_free(PyObject* const* args, Py_ssize_t nargs, Py_ssize_t fixed, long n,
               const char* fn, long& free, double& v) {
  free = -1;
  v = 0.0;
  if (nargs != fixed && nargs != fixed + 2) {
    PyErr_Format(PyExc_TypeError, "%s() takes %zd or %zd arguments (%zd given)", fn, fixed,
                 fixed + 2, nargs);
    return false;
  }
  return nargs == fixed || take_free_pair(args + fixed, n, fn, free, v);
}

PyObject* py_candidates(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "candidates";
  Arr seed, packed, T, Q;
  Model M;
  int64_t kind;
  long free;
  double v;
  if (nargs < 4) return PyErr_Format(PyExc_TypeError, "%s() takes 4 or 6 arguments", fn);
  if (!take_f64(args[3], {-1}, fn, "seed", seed) ||
      !take_free(args, nargs, 4, seed.dim(0), fn, free, v) ||
      !take_family(args[0], seed.dim(0), fn, kind, free) ||
      !take_model(args[1], seed.dim(0), fn, packed, M) ||
      !take_f64(args[2], {4, 4}, fn, "T_0_end", T))
    return nullptr;
  std::vector<double> buf(MAX_SOLUTIONS * M.n);
  long k = candidates(kind, M, T.d(), seed.d(), buf.data(), free, v);
  if (!new_array({k, M.n}, NPY_DOUBLE, Q)) return nullptr;
  std::copy(buf.begin(), buf.begin() + k * M.n, Q.d());
  return Q.release();
}

PyObject* py_solutions(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "solutions";
  Arr v3[3], packed, T, Q, ep, eo, inside;
  Model M;
  int64_t kind;
  double tol_p, tol_o, v;
  bool position_only, far;
  long free;
  if (nargs < 10) return PyErr_Format(PyExc_TypeError, "%s() takes 10 or 12 arguments", fn);
  if (!take_f64(args[3], {-1}, fn, "seed", v3[0])) return nullptr;
  long n = v3[0].dim(0);
  if (!take_free(args, nargs, 10, n, fn, free, v) || !take_family(args[0], n, fn, kind, free) ||
      !take_model(args[1], n, fn, packed, M) || !take_f64(args[2], {4, 4}, fn, "T_0_end", T) ||
      !take_vectors(args + 4, {"lo", "hi"}, n, fn, v3 + 1) ||
      !take_double(args[6], fn, "tol_p", tol_p) || !take_double(args[7], fn, "tol_o", tol_o) ||
      !take_bool(args[8], fn, "position_only", position_only) ||
      !take_bool(args[9], fn, "farthest_from_limits", far))
    return nullptr;
  std::vector<double> out(MAX_SOLUTIONS * n), e_p(MAX_SOLUTIONS), e_o(MAX_SOLUTIONS);
  bool ins[MAX_SOLUTIONS];
  long m = solutions(kind, M, T.d(), v3[0].d(), v3[1].d(), v3[2].d(), tol_p, tol_o,
                     position_only, far, out.data(), e_p.data(), e_o.data(), ins, free, v);
  if (!new_array({m, n}, NPY_DOUBLE, Q) || !new_array({m}, NPY_DOUBLE, ep) ||
      !new_array({m}, NPY_DOUBLE, eo) || !new_array({m}, NPY_BOOL, inside))
    return nullptr;
  std::copy(out.begin(), out.begin() + m * n, Q.d());
  std::copy(e_p.begin(), e_p.begin() + m, ep.d());
  std::copy(e_o.begin(), e_o.begin() + m, eo.d());
  std::copy(ins, ins + m, inside.b());
  return tuple_of({Q.release(), ep.release(), eo.release(), inside.release()});
}

// An exact float64, C-contiguous, aligned, native-endian array of this shape (no copy).
bool plain(PyObject* o, std::initializer_list<long> shape) {
  if (!PyArray_CheckExact(o)) return false;
  auto* a = reinterpret_cast<PyArrayObject*>(o);
  if (PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISCARRAY_RO(a) || !PyArray_ISNOTSWAPPED(a) ||
      PyArray_NDIM(a) != static_cast<int>(shape.size()))
    return false;
  int i = 0;
  for (long d : shape)
    if (PyArray_DIM(a, i++) != d) return false;
  return true;
}

// solve_closed_form's one call. False unless T is a plain (4, 4) homogeneous transform within
// tol and seed a plain finite (n,) vector, n the length of lo (the caller then checks them
// with its messages and calls again); None when the closed form finds no solution; else the
// IKResult (the class set_ik_result registered) with every solution as solutions() orders
// them, the answer q (a copy) being the first within the limits (SUCCESS), or the first
// (JOINT_LIMITS) when none is.
PyObject* py_solve(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "solve";
  Arr v2[2], packed, Q, q;
  Model M;
  int64_t kind;
  long free;
  double tol_p, tol_o, v, tol;
  bool position_only, far;
  if (!nargs_is(fn, nargs, 14) || !take_double(args[12], fn, "tol", tol)) return nullptr;
  if (!PyUnicode_Check(args[13]))
    return PyErr_Format(PyExc_TypeError, "%s: solver: expected a str", fn);
  if (!take_f64(args[4], {-1}, fn, "lo", v2[0])) return nullptr;
  long n = v2[0].dim(0);                         // the model's joints; seed must have as many
  if (!plain(args[2], {4, 4}) || !plain(args[3], {n})) Py_RETURN_FALSE;
  auto data = [](PyObject* o) {
    return static_cast<const double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(o)));
  };
  const double *T = data(args[2]), *seed = data(args[3]);
  if (!transform_ok(m4(T), tol) || first_bad(seed, n) >= 0) Py_RETURN_FALSE;
  if (!take_free_pair(args + 10, n, fn, free, v) || !take_family(args[0], n, fn, kind, free) ||
      !take_model(args[1], n, fn, packed, M) || !take_f64(args[5], {n}, fn, "hi", v2[1]) ||
      !take_double(args[6], fn, "tol_p", tol_p) || !take_double(args[7], fn, "tol_o", tol_o) ||
      !take_bool(args[8], fn, "position_only", position_only) ||
      !take_bool(args[9], fn, "farthest_from_limits", far))
    return nullptr;
  const IKResultKind& R = ik_result_kind;
  if (!R.type) return PyErr_Format(PyExc_RuntimeError, "%s: IKResult is not registered", fn);
  double out[MAX_SOLUTIONS * MAX_AXES], e_p[MAX_SOLUTIONS], e_o[MAX_SOLUTIONS];
  bool ins[MAX_SOLUTIONS];
  long m = solutions(kind, M, T, seed, v2[0].d(), v2[1].d(), tol_p, tol_o, position_only, far,
                     out, e_p, e_o, ins, free, v, true);
  if (m <= 0) Py_RETURN_NONE;
  long i = answer_of(ins, m);
  bool success = ins[i];
  if (!new_array({m, n}, NPY_DOUBLE, Q) || !new_array({n}, NPY_DOUBLE, q)) return nullptr;
  std::copy(out, out + m * n, Q.d());
  std::copy(out + i * n, out + (i + 1) * n, q.d());
  PyObject* flags = PyList_New(m);
  if (!flags) return nullptr;
  for (long j = 0; j < m; ++j) {
    PyObject* b = ins[j] ? Py_True : Py_False;
    Py_INCREF(b);
    PyList_SET_ITEM(flags, j, b);
  }
  PyObject* status = success ? R.success : R.joint_limits;
  PyObject* message = success ? R.solved : PyUnicode_FromFormat(
      "%ld solution(s), none within the joint limits", m);
  Py_INCREF(status);
  if (success) Py_INCREF(message);
  Py_INCREF(args[13]);
  return new_ik_result({status, q.release(), PyFloat_FromDouble(e_p[i]),
                        PyFloat_FromDouble(e_o[i]), message, Q.release(), flags,
                        PyLong_FromLong(0), args[13]});
}

// set_ik_result(cls, SUCCESS, JOINT_LIMITS): the IKResult class solve() returns (a subclass of
// IKResultBase) and its two statuses.
PyObject* py_set_ik_result(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "set_ik_result";
  if (!nargs_is(fn, nargs, 3)) return nullptr;
  if (!PyType_Check(args[0]) ||
      !PyType_IsSubtype(reinterpret_cast<PyTypeObject*>(args[0]), &ik_result_base_type))
    return PyErr_Format(PyExc_TypeError, "%s: cls: expected a subclass of IKResultBase", fn);
  PyObject* solved = PyUnicode_InternFromString("solved");
  if (!solved) return nullptr;
  IKResultKind& R = ik_result_kind;
  Py_XDECREF(reinterpret_cast<PyObject*>(R.type));
  Py_XDECREF(R.success);
  Py_XDECREF(R.joint_limits);
  Py_XDECREF(R.solved);
  Py_INCREF(args[0]);
  Py_INCREF(args[1]);
  Py_INCREF(args[2]);
  R = {reinterpret_cast<PyTypeObject*>(args[0]), args[1], args[2], solved};
  Py_RETURN_NONE;
}

// The first of `values` for which joint `free_index` held there gives a closed-form solution
// within the limits, or -1; -2 when `budget` seconds ran out first (the free-joint search of
// solve_ik, one compiled loop instead of a Python call per value).
PyObject* py_free_search(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "free_search";
  Arr seed, packed, T, lo, hi, values;
  Model M;
  int64_t kind, free;
  double tol_p, tol_o, budget;
  bool position_only;
  if (!nargs_is(fn, nargs, 12) || !take_f64(args[3], {-1}, fn, "seed", seed) ||
      !take_int(args[9], fn, "free_index", free))
    return nullptr;
  long n = seed.dim(0);
  if (free < 0 || free >= n)
    return PyErr_Format(PyExc_ValueError, "%s: free_index %lld is not a joint index 0..%ld",
                        fn, static_cast<long long>(free), n - 1);
  if (!take_family(args[0], n, fn, kind, free) || !take_model(args[1], n, fn, packed, M) ||
      !take_f64(args[2], {4, 4}, fn, "T_0_end", T) || !take_f64(args[4], {n}, fn, "lo", lo) ||
      !take_f64(args[5], {n}, fn, "hi", hi) || !take_double(args[6], fn, "tol_p", tol_p) ||
      !take_double(args[7], fn, "tol_o", tol_o) ||
      !take_bool(args[8], fn, "position_only", position_only) ||
      !take_f64(args[10], {-1}, fn, "values", values) ||
      !take_double(args[11], fn, "budget", budget))
    return nullptr;
  long found = -1;
  {
    NoGil nogil(true);
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(budget);
    double out[MAX_SOLUTIONS * MAX_AXES], ep[MAX_SOLUTIONS], eo[MAX_SOLUTIONS];
    bool ins[MAX_SOLUTIONS];
    for (long i = 0; i < values.size() && found == -1; ++i) {
      if (i > 0 && std::chrono::steady_clock::now() > end) {
        found = -2;
        break;
      }
      double v = values.d()[i];
      if (!std::isfinite(v)) continue;
      long m = solutions(kind, M, T.d(), seed.d(), lo.d(), hi.d(), tol_p, tol_o, position_only,
                         false, out, ep, eo, ins, static_cast<long>(free), v, true);
      for (long j = 0; j < m && found == -1; ++j)
        if (ins[j]) found = i;
    }
  }
  return PyLong_FromLong(found);
}

// For each target k of T (N, 4, 4): the best closed-form solution within the limits
// (closest to seeds[k], or with path to the previous answer), whether there is one, and its
// FK errors |e_p|, |e_o| (inf where there is none). seeds (N, n), or (1, n): one for all.
// With check_tol > 0 each target is also checked as transform_ok(T_k, check_tol) in its own
// thread (the caller's check_transform, without a pass of its own); the last result is the
// first target that fails it, or -1 (that target is not solved: the caller raises).
PyObject* py_solutions_batch(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "solutions_batch";
  Arr seeds, packed, T, lo, hi, Q, found, ep, eo;
  Model M;
  int64_t kind;
  double tol_p, tol_o, check_tol;
  bool position_only, path;
  if (!nargs_is(fn, nargs, 11) || !take_f64(args[3], {-1, -1}, fn, "seeds", seeds) ||
      !take_f64(args[2], {-1, 4, 4}, fn, "T", T))
    return nullptr;
  long N = T.dim(0), n = seeds.dim(1);
  if (seeds.dim(0) != N && seeds.dim(0) != 1)
    return PyErr_Format(PyExc_ValueError, "%s: seeds: expected %ld rows or 1, got %ld", fn, N,
                        seeds.dim(0));
  if (!take_family(args[0], n, fn, kind, -1) || !take_model(args[1], n, fn, packed, M) ||
      !take_f64(args[4], {n}, fn, "lo", lo) ||
      !take_f64(args[5], {n}, fn, "hi", hi) || !take_double(args[6], fn, "tol_p", tol_p) ||
      !take_double(args[7], fn, "tol_o", tol_o) ||
      !take_bool(args[8], fn, "position_only", position_only) ||
      !take_bool(args[9], fn, "path", path) ||
      !take_double(args[10], fn, "check_tol", check_tol) || !new_array({N, n}, NPY_DOUBLE, Q) ||
      !new_array({N}, NPY_BOOL, found) || !new_array({N}, NPY_DOUBLE, ep) ||
      !new_array({N}, NPY_DOUBLE, eo))
    return nullptr;
  const double *Tt = T.d(), *S = seeds.d(), *L = lo.d(), *H = hi.d();
  double *q = Q.d(), *e_p = ep.d(), *e_o = eo.d();
  bool* ok = found.b();
  long seed_step = seeds.dim(0) == 1 ? 0 : n;
  FirstIndex bad(N);
  // false for a target that fails the check (the chunk's first such is noted)
  auto one = [&](long c, long k, const double* seed) {
    if (check_tol > 0.0 && !transform_ok(m4(Tt + 16 * k), check_tol)) {
      bad.note(c, k);
      ok[k] = false;
      e_p[k] = e_o[k] = INF;
    } else {
      ok[k] = best_solution(kind, M, Tt + 16 * k, seed, L, H, tol_p, tol_o, position_only,
                            q + n * k, e_p[k], e_o[k]);
    }
    if (!ok[k]) std::copy(seed, seed + n, q + n * k);
  };
  bool done;
  {
    NoGil nogil(N >= 16);
    if (path) {
      done = parallel_for(N, N + 1, [&](long c, long lo_, long hi_) {
        for (long k = lo_; k < hi_; ++k) one(c, k, k == 0 ? S : q + n * (k - 1));
      });
    } else if (lanes4::in_lanes(kind, M)) {
      // four targets at a time through the kernel (lanes4: the same answers, bit for bit)
      done = parallel_for(N, CHAIN_MIN_PARALLEL, [&](long c, long lo_, long hi_) {
        long k = lo_;
        for (; k + 4 <= hi_; k += 4) {
          bool valid = true;
          for (long t = k; t < k + 4 && valid; ++t)
            valid = !(check_tol > 0.0) || transform_ok(m4(Tt + 16 * t), check_tol);
          if (!valid) {
            for (long t = k; t < k + 4; ++t) one(c, t, S + seed_step * t);
            continue;
          }
          const double* ends[4] = {Tt + 16 * k, Tt + 16 * (k + 1), Tt + 16 * (k + 2),
                                   Tt + 16 * (k + 3)};
          const double* sd[4];
          double* out[4];
          for (int t = 0; t < 4; ++t) {
            sd[t] = S + seed_step * (k + t);
            out[t] = q + n * (k + t);
          }
          lanes4::best_solutions(kind, M, ends, sd, L, H, tol_p, tol_o, position_only, ok + k,
                                 out, e_p + k, e_o + k);
          for (int t = 0; t < 4; ++t)
            if (!ok[k + t]) std::copy(sd[t], sd[t] + n, out[t]);
        }
        for (; k < hi_; ++k) one(c, k, S + seed_step * k);
      });
    } else {
      done = parallel_for(N, CHAIN_MIN_PARALLEL, [&](long c, long lo_, long hi_) {
        for (long k = lo_; k < hi_; ++k) one(c, k, S + seed_step * k);
      });
    }
  }
  if (!done) return out_of_memory(fn);
  return tuple_of({Q.release(), found.release(), ep.release(), eo.release(),
                   PyLong_FromLong(bad.get())});
}

// -- pre-serialized messages ---------------------------------------------------------------

PyObject* py_patched(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "patched";
  Arr tmpl, row_at, rows, values, stamp_at;
  int64_t sec, nanosec;
  if (!nargs_is(fn, nargs, 7) || !take(args[0], NPY_UINT8, {-1}, fn, "template", tmpl) ||
      !take(args[1], NPY_INT64, {-1}, fn, "row_at", row_at) ||
      !take(args[2], NPY_INT64, {row_at.dim(0)}, fn, "rows", rows) ||
      !take_f64(args[3], {-1, VALUE_COLUMNS}, fn, "values", values) ||
      !take(args[4], NPY_INT64, {-1}, fn, "stamp_at", stamp_at) ||
      !take_int(args[5], fn, "sec", sec) || !take_int(args[6], fn, "nanosec", nanosec))
    return nullptr;
  long size = tmpl.size();
  for (long i = 0; i < row_at.dim(0); ++i) {
    int64_t at = row_at.i64()[i], r = rows.i64()[i];
    if (at < 0 || at + ROW_BYTES > size || r < 0 || r >= values.dim(0))
      return PyErr_Format(PyExc_ValueError, "%s: row %ld: value row %lld at byte %lld does not "
                          "fit (%ld value rows, %ld bytes)", fn, i, static_cast<long long>(r),
                          static_cast<long long>(at), values.dim(0), size);
  }
  for (long j = 0; j < stamp_at.dim(0); ++j) {
    int64_t at = stamp_at.i64()[j];
    if (at < 0 || at + 8 > size)
      return PyErr_Format(PyExc_ValueError, "%s: stamp_at[%ld] = %lld outside %ld bytes", fn, j,
                          static_cast<long long>(at), size);
  }
  PyObject* out = PyBytes_FromStringAndSize(nullptr, size);
  if (!out) return nullptr;
  patch(tmpl.u8(), size, row_at.i64(), rows.i64(), row_at.dim(0), values.d(), stamp_at.i64(),
        stamp_at.dim(0), sec, nanosec, reinterpret_cast<uint8_t*>(PyBytes_AS_STRING(out)));
  return out;
}

PyObject* py_num_threads(PyObject*, PyObject* const*, Py_ssize_t nargs) {
  if (!nargs_is("num_threads", nargs, 0)) return nullptr;
  return PyLong_FromLong(available_threads());
}

#define FAST(name, doc) \
  { #name, reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)(void)>(py_##name)), \
    METH_FASTCALL, doc }

PyMethodDef methods[] = {
    FAST(quaternion_from_matrix, "(R (N, 3, 3), check, tol) -> ((N, 4) x y z w, first bad)"),
    FAST(matrix_from_quaternion, "(q (N, 4), check, tol) -> ((N, 3, 3), first bad)"),
    FAST(axis_angle_from_matrix, "(R (N, 3, 3), check, tol) -> ((N, 4) kx ky kz theta, bad)"),
    FAST(matrix_from_axis_angle, "(k (N, 3), theta (N,)) -> ((N, 3, 3), first bad)"),
    FAST(euler_zyz_from_matrix, "(R (N, 3, 3), check, tol, singular_tol) -> ((N, 3), bad)"),
    FAST(matrix_from_euler_zyz, "(a (N, 3)) -> ((N, 3, 3), first bad)"),
    FAST(invert_transform, "(T (N, 4, 4), check, tol) -> ((N, 4, 4), first bad)"),
    FAST(transform_ok, "(T (4, 4), tol) -> whether T is a homogeneous transform within tol"),
    FAST(first_bad_transform, "(T (N, 4, 4), tol) -> index of the first non-transform, or -1"),
    FAST(first_bad, "(x) -> flat index of the first non-finite entry, or -1"),
    FAST(link_transforms, "(q (N, n), params (n, 6), modified) -> A (N, n, 4, 4), eq. 3.10"),
    FAST(forward_kinematics, "(q (..., n), packed) -> frames (..., m, 4, 4), eq. 3.3"),
    FAST(jacobian, "(q (..., n), packed, in_tool_frame) -> J (..., 6, n)"),
    FAST(stream_values, "(q (v,) or (N, v), packed or None, tf_joint, tf_left, tf_right, "
                        "tree_var, tree_kind, tree_motion, tree_origin) -> (tf (k + t, 7), "
                        "poses (m - 1, 7)), with a leading N for a batch"),
    FAST(pose_error_batch, "(T (N, 4, 4), T_target (N, 4, 4)) -> (e (N, 6), |e_p|, |e_o|)"),
    FAST(end_error, "(q, packed, T_target) -> (|e_p|, |e_o|) of the end frame"),
    FAST(solution_score, "(q, seed, lo, hi, farthest_from_limits) -> order key"),
    FAST(trig_atan2, "(y, x) -> (vector atan2, scalar atan2): the closed forms' own"),
    FAST(trig_sincos, "(x) -> (vector sin, cos, scalar sin, cos): the closed forms' own"),
    FAST(wrap_into_limits, "(q, seed, lo, hi, packed) -> shifted into the limits (q in place)"),
    FAST(lm_solve, "(seed, packed, T, lo, hi, w, tol_p, tol_o, position_only, max_iterations, "
                   "first, last, rs_base) -> (q, |e_p|, |e_o|, iterations, next, ok)"),
    FAST(lm_batch, "(Q0, packed, T, lo, hi, w, tol_p, tol_o, position_only, max_iterations, "
                   "restarts, seed, path) -> (Q, |e_p|, |e_o|, ok)"),
    FAST(candidates, "(kind, packed, T_0_end, seed[, free_index, free_value]) -> raw "
                     "closed-form joint vectors (k, n)"),
    FAST(solve, "(kind, packed, T_0_end, seed, lo, hi, tol_p, tol_o, position_only, "
                "farthest_from_limits, free_index, free_value, tol, solver) -> IKResult, None "
                "(no solution) or False (an argument to check first)"),
    FAST(set_ik_result, "(cls, SUCCESS, JOINT_LIMITS): the IKResult class solve() returns"),
    FAST(solutions, "(kind, packed, T_0_end, seed, lo, hi, tol_p, tol_o, position_only, "
                    "farthest_from_limits[, free_index, free_value]) -> (Q, |e_p|, |e_o|, "
                    "within limits)"),
    FAST(free_search, "(kind, packed, T, seed, lo, hi, tol_p, tol_o, position_only, "
                      "free_index, values, budget) -> first value index with a solution, -1 "
                      "(none), -2 (out of time)"),
    FAST(solutions_batch, "(kind, packed, T (N, 4, 4), seeds (N or 1, n), lo, hi, tol_p, tol_o, "
                          "position_only, path, check_tol) -> (Q (N, n), found (N,), |e_p|, "
                          "|e_o|, first bad target or -1)"),
    FAST(patched, "(template, row_at, rows, values, stamp_at, sec, nanosec) -> bytes"),
    FAST(num_threads, "() -> threads a large batch is split over"),
    {nullptr, nullptr, 0, nullptr}};

PyModuleDef module = {PyModuleDef_HEAD_INIT, "_native",
                      "Compiled kernels of dh_kinematics (C++17, CPython and NumPy C API).", -1,
                      methods, nullptr, nullptr, nullptr, nullptr};

}  // namespace

PyMODINIT_FUNC PyInit__native(void) {
  import_array();
  if (PyType_Ready(&ik_result_base_type) < 0) return nullptr;
  PyObject* m = PyModule_Create(&module);
  if (!m) return nullptr;
  Py_INCREF(&ik_result_base_type);
  auto* base = reinterpret_cast<PyObject*>(&ik_result_base_type);
  if (PyModule_AddObject(m, "IKResultBase", base) < 0) {
    Py_DECREF(&ik_result_base_type);
    Py_DECREF(m);
    return nullptr;
  }
  PyObject* codes = PyTuple_New(std::size(FAMILY_CODES));
  if (!codes) return nullptr;
  for (size_t i = 0; i < std::size(FAMILY_CODES); ++i)
    PyTuple_SET_ITEM(codes, i, PyLong_FromLong(FAMILY_CODES[i]));
  if (PyModule_AddIntConstant(m, "ROW_SIZE", ROW_SIZE) < 0 ||
      PyModule_AddIntConstant(m, "PRISMATIC_COLUMN", PRISMATIC_COLUMN) < 0 ||
      PyModule_AddIntConstant(m, "TOOL_SIZE", TOOL_SIZE) < 0 ||
      PyModule_AddIntConstant(m, "MAX_SOLUTIONS", MAX_SOLUTIONS) < 0 ||
      PyModule_AddIntConstant(m, "PLANAR_2R", PLANAR_2R) < 0 ||
      PyModule_AddIntConstant(m, "PLANAR_3R", PLANAR_3R) < 0 ||
      PyModule_AddIntConstant(m, "UR", UR) < 0 ||
      PyModule_AddIntConstant(m, "SPHERICAL_WRIST", SPHERICAL_WRIST) < 0 ||
      PyModule_AddIntConstant(m, "RRP_SPHERICAL_WRIST", RRP_SPHERICAL_WRIST) < 0 ||
      PyModule_AddIntConstant(m, "WRIST_2_3_PARALLEL", WRIST_2_3_PARALLEL) < 0 ||
      PyModule_AddIntConstant(m, "WRIST_1_2_INTERSECTING", WRIST_1_2_INTERSECTING) < 0 ||
      PyModule_AddIntConstant(m, "THREE_PARALLEL", THREE_PARALLEL) < 0 ||
      PyModule_AddIntConstant(m, "SCARA", SCARA) < 0 ||
      PyModule_AddIntConstant(m, "CYLINDRICAL", CYLINDRICAL) < 0 ||
      PyModule_AddIntConstant(m, "CARTESIAN", CARTESIAN) < 0 ||
      PyModule_AddIntConstant(m, "BASE_WRIST_4_5_PARALLEL", BASE_WRIST_4_5_PARALLEL) < 0 ||
      PyModule_AddIntConstant(m, "BASE_WRIST_5_6_INTERSECTING", BASE_WRIST_5_6_INTERSECTING) < 0 ||
      PyModule_AddIntConstant(m, "WRIST_GENERAL", WRIST_GENERAL) < 0 ||
      PyModule_AddIntConstant(m, "VALUE_COLUMNS", VALUE_COLUMNS) < 0 ||
      PyModule_AddObject(m, "CODES", codes) < 0 ||
      PyModule_AddObject(m, "LAMBDA_0", PyFloat_FromDouble(LAMBDA_0)) < 0) {
    Py_DECREF(m);
    return nullptr;
  }
  return m;
}
