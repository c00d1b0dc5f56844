// The IK area, numerical: damped least squares (ik/numeric.hpp), the pose error, the 2 pi
// shift and the closed forms' own atan2 / sincos for the tests.
#include "bind/args.hpp"
#include "ik/analytic.hpp"

namespace dhk {
namespace bind {
namespace {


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

// shift_into_limits(Q (k, n), seed, lo, hi, packed) -> (Q shifted, within limits (k,)): the
// closed forms' 2 pi shift (ik/numeric.hpp) of each row, for solvers outside the kernels.
PyObject* py_shift_into_limits(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "shift_into_limits";
  Arr Q, v[3], packed, out, inside;
  Model M;
  if (!nargs_is(fn, nargs, 5) || !take_f64(args[0], {-1, -1}, fn, "Q", Q)) return nullptr;
  long k = Q.dim(0), n = Q.dim(1);
  if (n > MAX_JOINTS_SHIFTED)
    return PyErr_Format(PyExc_ValueError, "%s: Q: %ld joints, at most %ld", fn, n,
                        MAX_JOINTS_SHIFTED);
  if (!take_vectors(args + 1, {"seed", "lo", "hi"}, n, fn, v) ||
      !take_model(args[4], n, fn, packed, M) || !new_array({k, n}, NPY_DOUBLE, out) ||
      !new_array({k}, NPY_BOOL, inside))
    return nullptr;
  std::copy(Q.d(), Q.d() + k * n, out.d());
  for (long r = 0; r < k; ++r)
    inside.b()[r] = shift_into_limits(out.d() + r * n, v[0].d(), v[1].d(), v[2].d(), M);
  return tuple_of({out.release(), inside.release()});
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

// kernels.ik.LMOptions, the options lm_solve and lm_batch share: lo, hi, w, tol_p, tol_o,
// position_only, max_iterations.
struct LmArgs {
  Arr lo, hi, w;
  double tol_p, tol_o;
  bool position_only;
  int64_t max_iterations;
  bool take(PyObject* o, long n, const char* fn) {
    PyObject* a[7];
    return take_items(o, 7, fn, "options", a) && (take_f64(a[0], {n}, fn, "lo", lo) &&
            take_f64(a[1], {n}, fn, "hi", hi) &&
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
  if (!nargs_is(fn, nargs, 7) || !take_f64(args[0], {-1}, fn, "seed", seed) ||
      !take_model(args[1], seed.dim(0), fn, packed, M) ||
      !take_f64(args[2], {4, 4}, fn, "T_target", T) || !a.take(args[3], M.n, fn) ||
      !take_int(args[4], fn, "first", first) || !take_int(args[5], fn, "last", last) ||
      !take_int(args[6], fn, "rs_base", rs_base) || !new_array({M.n}, NPY_DOUBLE, q))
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
  if (!nargs_is(fn, nargs, 7) || !take_f64(args[0], {-1, -1}, fn, "Q0", Q0) ||
      !take_model(args[1], Q0.dim(1), fn, packed, M) ||
      !take_f64(args[2], {Q0.dim(0), 4, 4}, fn, "T", T) || !a.take(args[3], M.n, fn) ||
      !take_int(args[4], fn, "restarts", restarts) || !take_int(args[5], fn, "seed", seed) ||
      !take_bool(args[6], fn, "path", path))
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

}  // namespace

PyMethodDef ik_numeric_methods[] = {
    FAST(pose_error_batch, "(T (N, 4, 4), T_target (N, 4, 4)) -> (e (N, 6), |e_p|, |e_o|)"),
    FAST(end_error, "(q, packed, T_target) -> (|e_p|, |e_o|) of the end frame"),
    FAST(solution_score, "(q, seed, lo, hi, farthest_from_limits) -> order key"),
    FAST(trig_atan2, "(y, x) -> (vector atan2, scalar atan2): the closed forms' own"),
    FAST(trig_sincos, "(x) -> (vector sin, cos, scalar sin, cos): the closed forms' own"),
    FAST(shift_into_limits, "(Q (k, n), seed, lo, hi, packed) -> (Q shifted by 2 pi into the "
                            "limits nearest the seed, within limits (k,))"),
    FAST(lm_solve, "(seed, packed, T, options (lo, hi, w, tol_p, tol_o, position_only, "
                   "max_iterations), first, last, rs_base) -> (q, |e_p|, |e_o|, iterations, "
                   "next, ok)"),
    FAST(lm_batch, "(Q0, packed, T, options (as lm_solve's), restarts, seed, path) -> (Q, "
                   "|e_p|, |e_o|, ok)"),
    {nullptr, nullptr, 0, nullptr}};

}  // namespace bind
}  // namespace dhk
