// The transforms area: ch. 2 conversions of (N, ...) batches (transforms.hpp).
#include "bind/args.hpp"
#include "transforms.hpp"

namespace dhk {
namespace bind {
namespace {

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

PyObject* py_quaternion_slerp(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "quaternion_slerp";
  Arr q0, q1, t, out;
  if (!nargs_is(fn, nargs, 3) || !take_f64(args[0], {-1, 4}, fn, "q0", q0) ||
      !take_f64(args[1], {q0.dim(0), 4}, fn, "q1", q1) ||
      !take_f64(args[2], {q0.dim(0)}, fn, "t", t))
    return nullptr;
  long N = q0.dim(0);
  if (!new_array({N, 4}, NPY_DOUBLE, out)) return nullptr;
  for (long k = 0; k < N; ++k) quaternion_slerp(q0.d() + 4 * k, q1.d() + 4 * k, t.d()[k],
                                                out.d() + 4 * k);
  return out.release();
}

PyObject* py_transforms_along_segments(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "transforms_along_segments";
  Arr p, quat, steps, T;
  if (!nargs_is(fn, nargs, 3) || !take_f64(args[0], {-1, 3}, fn, "p", p) ||
      !take_f64(args[1], {p.dim(0), 4}, fn, "quat", quat) ||
      !take(args[2], NPY_INT64, {p.dim(0) - 1}, fn, "steps", steps))
    return nullptr;
  if (p.dim(0) < 1) return PyErr_Format(PyExc_ValueError, "%s: p: no pose", fn);
  long W = steps.dim(0), K = 0;
  for (long s = 0; s < W; ++s) {
    long m = steps.i64()[s];
    if (m < 1 || m > (1L << 40))
      return PyErr_Format(PyExc_ValueError, "%s: steps[%ld] = %ld: expected >= 1", fn, s, m);
    K += m;
  }
  if (!new_array({K, 4, 4}, NPY_DOUBLE, T)) return nullptr;
  transforms_along_segments(p.d(), quat.d(), steps.i64(), W, T.d());
  return T.release();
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

}  // namespace

PyMethodDef transforms_methods[] = {
    FAST(quaternion_from_matrix, "(R (N, 3, 3), check, tol) -> ((N, 4) x y z w, first bad)"),
    FAST(matrix_from_quaternion, "(q (N, 4), check, tol) -> ((N, 3, 3), first bad)"),
    FAST(quaternion_slerp, "(q0 (N, 4), q1 (N, 4), t (N,)) -> (N, 4) on the shorter arc"),
    FAST(transforms_along_segments, "(p (W + 1, 3), quat (W + 1, 4), steps (W,)) -> T (sum "
                                    "steps, 4, 4) of the straight lines (lerp, slerp)"),
    FAST(axis_angle_from_matrix, "(R (N, 3, 3), check, tol) -> ((N, 4) kx ky kz theta, bad)"),
    FAST(matrix_from_axis_angle, "(k (N, 3), theta (N,)) -> ((N, 3, 3), first bad)"),
    FAST(euler_zyz_from_matrix, "(R (N, 3, 3), check, tol, singular_tol) -> ((N, 3), bad)"),
    FAST(matrix_from_euler_zyz, "(a (N, 3)) -> ((N, 3, 3), first bad)"),
    FAST(invert_transform, "(T (N, 4, 4), check, tol) -> ((N, 4, 4), first bad)"),
    FAST(transform_ok, "(T (4, 4), tol) -> whether T is a homogeneous transform within tol"),
    FAST(first_bad_transform, "(T (N, 4, 4), tol) -> index of the first non-transform, or -1"),
    {nullptr, nullptr, 0, nullptr}};

}  // namespace bind
}  // namespace dhk
