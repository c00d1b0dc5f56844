// The chain area: A_i (eq. 3.10), the FK product and the Jacobian (chain.hpp).
#include "bind/args.hpp"
#include "tolerances.hpp"

namespace dhk {
namespace bind {
namespace {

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

PyObject* py_num_threads(PyObject*, PyObject* const*, Py_ssize_t nargs) {
  if (!nargs_is("num_threads", nargs, 0)) return nullptr;
  return PyLong_FromLong(available_threads());
}

}  // namespace

PyMethodDef chain_methods[] = {
    FAST(first_bad, "(x) -> flat index of the first non-finite entry, or -1"),
    FAST(link_transforms, "(q (N, n), params (n, 6), modified) -> A (N, n, 4, 4), eq. 3.10"),
    FAST(forward_kinematics, "(q (..., n), packed) -> frames (..., m, 4, 4), eq. 3.3"),
    FAST(jacobian, "(q (..., n), packed, in_tool_frame) -> J (..., 6, n)"),
    FAST(num_threads, "() -> threads a large batch is split over"),
    {nullptr, nullptr, 0, nullptr}};

// TOLERANCES: tolerances.hpp's table as a dict, name -> value.
int add_tolerances(PyObject* m) {
  PyObject* d = PyDict_New();
  if (!d) return -1;
  for (const ToleranceRow& row : TOLERANCE_TABLE) {
    PyObject* v = PyFloat_FromDouble(row.value);
    if (!v || PyDict_SetItemString(d, row.name, v) < 0) {
      Py_XDECREF(v);
      Py_DECREF(d);
      return -1;
    }
    Py_DECREF(v);
  }
  if (PyModule_AddObject(m, "TOLERANCES", d) < 0) {
    Py_DECREF(d);
    return -1;
  }
  return 0;
}

int add_chain_constants(PyObject* m) {
  return add_tolerances(m) < 0 || PyModule_AddIntConstant(m, "ROW_SIZE", ROW_SIZE) < 0 ||
                 PyModule_AddIntConstant(m, "PRISMATIC_COLUMN", PRISMATIC_COLUMN) < 0 ||
                 PyModule_AddIntConstant(m, "TOOL_SIZE", TOOL_SIZE) < 0
             ? -1
             : 0;
}

}  // namespace bind
}  // namespace dhk
