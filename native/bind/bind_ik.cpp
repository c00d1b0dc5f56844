// The IK area, closed forms: their plans' kernels (ik/analytic.hpp), the batch and paths.
#include "bind/args.hpp"
#include "bind/ik_plan.hpp"
#include "ik/analytic.hpp"
#include "ik/batch.hpp"
#include "ik/path.hpp"
#include "bind/ik_result.hpp"
#include <chrono>

namespace dhk {
namespace bind {
namespace {

// -- closed forms --------------------------------------------------------------------------

// A plan's kernel (family code) for a model of n joints, free the joint held (or -1).
bool take_kernel(PyObject* kind_obj, long n, const char* fn, Kernel& K, long free) {
  int64_t kind;
  if (!take_int(kind_obj, fn, "kind", kind)) return false;
  long need = family_joints(kind);
  if (need < 0) {
    PyErr_Format(PyExc_ValueError, "%s: unknown analytic family code %lld", fn,
                 static_cast<long long>(kind));
    return false;
  }
  if (n - (free >= 0 ? 1 : 0) != need) {
    PyErr_Format(PyExc_ValueError, "%s: family code %lld solves %ld joints, the model has %ld%s",
                 fn, static_cast<long long>(kind), need, n, free >= 0 ? " (one held)" : "");
    return false;
  }
  K = Kernel{static_cast<long>(kind)};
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

// kernels.ik.ClosedForm (kind, packed, lo, hi, plan): a robot's closed form, as its plan has
// it. lo (n,) gives the joints; free is the joint held (or -1), checked against the kernel;
// plan: None or the ik_plan() capsule of the family's arm (bind_ik_plan.cpp).
struct Form {
  Kernel K;
  Arr packed, lo, hi;
  Model M;
  PyObject* items[5];
  bool take_limits(PyObject* o, const char* fn) {
    return take_items(o, 5, fn, "form", items) && take_f64(items[2], {-1}, fn, "lo", lo) &&
           take_f64(items[3], {lo.dim(0)}, fn, "hi", hi);
  }
  long n() const { return lo.dim(0); }
  bool take_plan(const char* fn) {
    if (items[4] == Py_None) return true;
    K.plan = ik_plan_of(items[4], fn);
    if (!K.plan) return false;
    if (K.plan->family != K.family || K.plan->C.n != n()) {
      PyErr_Format(PyExc_ValueError, "%s: plan: made for family code %ld of %ld joints, the "
                   "form has family code %ld of %ld joints", fn, K.plan->family, K.plan->C.n,
                   K.family, n());
      return false;
    }
    return true;
  }
  bool take_rest(const char* fn, long free) {
    return take_kernel(items[0], n(), fn, K, free) && take_model(items[1], n(), fn, packed, M) &&
           take_plan(fn);
  }
  bool take(PyObject* o, const char* fn, long free) {
    return take_limits(o, fn) && take_rest(fn, free);
  }
};

// kernels.ik.Tolerances (tol_p, tol_o, position_only, farthest_from_limits, check_tol): which
// solutions count, their order, and (check_tol > 0) the check of each target as a transform.
struct Tolerances {
  double tol_p, tol_o, check_tol;
  bool position_only, far;
  bool take(PyObject* o, const char* fn) {
    PyObject* a[5];
    return take_items(o, 5, fn, "tolerances", a) && take_double(a[0], fn, "tol_p", tol_p) &&
           take_double(a[1], fn, "tol_o", tol_o) &&
           take_bool(a[2], fn, "position_only", position_only) &&
           take_bool(a[3], fn, "farthest_from_limits", far) &&
           take_double(a[4], fn, "check_tol", check_tol);
  }
};

PyObject* py_candidates(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "candidates";
  Arr seed, packed, T, Q;
  Model M;
  Kernel K;
  long free;
  double v;
  if (nargs < 4) return PyErr_Format(PyExc_TypeError, "%s() takes 4 or 6 arguments", fn);
  if (!take_f64(args[3], {-1}, fn, "seed", seed) ||
      !take_free(args, nargs, 4, seed.dim(0), fn, free, v) ||
      !take_kernel(args[0], seed.dim(0), fn, K, free) ||
      !take_model(args[1], seed.dim(0), fn, packed, M) ||
      !take_f64(args[2], {4, 4}, fn, "T_0_end", T))
    return nullptr;
  std::vector<double> buf(MAX_SOLUTIONS * M.n);
  long k = candidates(K, M, T.d(), seed.d(), buf.data(), free, v);
  if (!new_array({k, M.n}, NPY_DOUBLE, Q)) return nullptr;
  std::copy(buf.begin(), buf.begin() + k * M.n, Q.d());
  return Q.release();
}

PyObject* py_solutions(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "solutions";
  Form F;
  Tolerances tol;
  Arr seed, T, Q, ep, eo, inside;
  double v;
  long free;
  if (nargs < 4) return PyErr_Format(PyExc_TypeError, "%s() takes 4 or 6 arguments", fn);
  if (!F.take_limits(args[0], fn)) return nullptr;
  long n = F.n();
  if (!take_free(args, nargs, 4, n, fn, free, v) || !F.take_rest(fn, free) ||
      !take_f64(args[1], {4, 4}, fn, "T_0_end", T) || !take_f64(args[2], {n}, fn, "seed", seed) ||
      !tol.take(args[3], fn))
    return nullptr;
  std::vector<double> out(MAX_SOLUTIONS * n), e_p(MAX_SOLUTIONS), e_o(MAX_SOLUTIONS);
  bool ins[MAX_SOLUTIONS];
  long m = solutions(F.K, F.M, T.d(), seed.d(), F.lo.d(), F.hi.d(), tol.tol_p, tol.tol_o,
                     tol.position_only, tol.far, out.data(), e_p.data(), e_o.data(), ins, free,
                     v);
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

// solve_closed_form's one call: solve(form, T, seed, tolerances, free_index, free_value,
// solver). False unless T is a plain (4, 4) homogeneous transform within check_tol and seed a
// plain finite (n,) vector, n the length of lo (the caller then checks them
// with its messages and calls again); None when the closed form finds no solution; else the
// IKResult (the class set_ik_result registered) with every solution as solutions() orders
// them, the answer q (a copy) being the first within the limits (SUCCESS), or the first
// (JOINT_LIMITS) when none is.
PyObject* py_solve(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "solve";
  Form F;
  Tolerances tol;
  Arr Q, q;
  long free;
  double v;
  if (!nargs_is(fn, nargs, 7) || !tol.take(args[3], fn)) return nullptr;
  PyObject* solver = args[6];
  if (!PyUnicode_Check(solver))
    return PyErr_Format(PyExc_TypeError, "%s: solver: expected a str", fn);
  if (!F.take_limits(args[0], fn)) return nullptr;
  long n = F.n();                                // the model's joints; seed must have as many
  if (!plain(args[1], {4, 4}) || !plain(args[2], {n})) Py_RETURN_FALSE;
  auto data = [](PyObject* o) {
    return static_cast<const double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(o)));
  };
  const double *T = data(args[1]), *seed = data(args[2]);
  if (!transform_ok(m4(T), tol.check_tol) || first_bad(seed, n) >= 0) Py_RETURN_FALSE;
  if (!take_free_pair(args + 4, n, fn, free, v) || !F.take_rest(fn, free)) return nullptr;
  const IKResultKind& R = ik_result_kind;
  if (!R.type) return PyErr_Format(PyExc_RuntimeError, "%s: IKResult is not registered", fn);
  double out[MAX_SOLUTIONS * MAX_AXES], e_p[MAX_SOLUTIONS], e_o[MAX_SOLUTIONS];
  bool ins[MAX_SOLUTIONS];
  long m = solutions(F.K, F.M, T, seed, F.lo.d(), F.hi.d(), tol.tol_p, tol.tol_o,
                     tol.position_only, tol.far, out, e_p, e_o, ins, free, v, true);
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
  Py_INCREF(solver);
  return new_ik_result({status, q.release(), PyFloat_FromDouble(e_p[i]),
                        PyFloat_FromDouble(e_o[i]), message, Q.release(), flags,
                        PyLong_FromLong(0), solver});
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

// free_search(form, T_0_end, seed, tolerances, free_index, values, budget): the first of
// `values` for which joint `free_index` held there gives a closed-form solution within the
// limits, or -1; -2 when `budget` seconds ran out first (the free-joint search of solve_ik,
// one compiled loop instead of a Python call per value).
PyObject* py_free_search(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "free_search";
  Form F;
  Tolerances tol;
  Arr seed, T, values;
  int64_t free;
  double budget;
  if (!nargs_is(fn, nargs, 7) || !F.take_limits(args[0], fn) ||
      !take_int(args[4], fn, "free_index", free))
    return nullptr;
  long n = F.n();
  if (free < 0 || free >= n)
    return PyErr_Format(PyExc_ValueError, "%s: free_index %lld is not a joint index 0..%ld",
                        fn, static_cast<long long>(free), n - 1);
  if (!F.take_rest(fn, free) || !take_f64(args[1], {4, 4}, fn, "T_0_end", T) ||
      !take_f64(args[2], {n}, fn, "seed", seed) || !tol.take(args[3], fn) ||
      !take_f64(args[5], {-1}, fn, "values", values) ||
      !take_double(args[6], fn, "budget", budget))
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
      long m = solutions(F.K, F.M, T.d(), seed.d(), F.lo.d(), F.hi.d(), tol.tol_p,
                         tol.tol_o, tol.position_only, false, out, ep, eo, ins,
                         static_cast<long>(free), v, true);
      for (long j = 0; j < m && found == -1; ++j)
        if (ins[j]) found = i;
    }
  }
  return PyLong_FromLong(found);
}

// solutions_batch(form, T, seeds, tolerances, path). For each target k of T (N, 4, 4): the
// best closed-form solution within the limits (closest to seeds[k], or with path to the
// previous answer), whether there is one, and its FK errors |e_p|, |e_o| (inf where there
// is none). seeds (N, n), or (1, n): one for all.
// With check_tol > 0 each target is also checked as transform_ok(T_k, check_tol) in its own
// thread (the caller's check_transform, without a pass of its own); the last result is the
// first target that fails it, or -1 (that target is not solved: the caller raises).
PyObject* py_solutions_batch(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "solutions_batch";
  Form F;
  Tolerances tol;
  Arr seeds, T, Q, found, ep, eo;
  bool path;
  if (!nargs_is(fn, nargs, 5) || !F.take(args[0], fn, -1) ||
      !take_f64(args[1], {-1, 4, 4}, fn, "T", T) ||
      !take_f64(args[2], {-1, F.n()}, fn, "seeds", seeds) || !tol.take(args[3], fn) ||
      !take_bool(args[4], fn, "path", path))
    return nullptr;
  long N = T.dim(0), n = F.n();
  if (seeds.dim(0) != N && seeds.dim(0) != 1)
    return PyErr_Format(PyExc_ValueError, "%s: seeds: expected %ld rows or 1, got %ld", fn, N,
                        seeds.dim(0));
  if (tol.far)
    return PyErr_Format(PyExc_ValueError, "%s: tolerances: farthest_from_limits: the batch "
                        "gives each target's solution closest to its seed", fn);
  if (!new_array({N, n}, NPY_DOUBLE, Q) || !new_array({N}, NPY_BOOL, found) ||
      !new_array({N}, NPY_DOUBLE, ep) || !new_array({N}, NPY_DOUBLE, eo))
    return nullptr;
  const Model& M = F.M;
  Kernel K = F.K;
  double tol_p = tol.tol_p, tol_o = tol.tol_o, check_tol = tol.check_tol;
  bool position_only = tol.position_only;
  const double *Tt = T.d(), *S = seeds.d(), *L = F.lo.d(), *H = F.hi.d();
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
      ok[k] = best_solution(K, M, Tt + 16 * k, seed, L, H, tol_p, tol_o, position_only,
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
    } else if (lanes4::in_lanes(K)) {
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
          lanes4::best_solutions(K, M, ends, sd, L, H, tol_p, tol_o, position_only, ok + k,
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

// The arguments path_solutions and closed_form_path share: (form, T (N, 4, 4), q_start (n,),
// tolerances, free_index, free_value), checked.
struct PathArgs {
  Form F;
  Tolerances tol;
  Arr T, q0;
  long free;
  double v;
  bool take(const char* fn, PyObject* const* args, Py_ssize_t nargs, Py_ssize_t want) {
    if (!nargs_is(fn, nargs, want) || !F.take_limits(args[0], fn)) return false;
    long n = F.n();
    if (!take_free_pair(args + 4, n, fn, free, v) || !F.take_rest(fn, free) ||
        !take_f64(args[1], {-1, 4, 4}, fn, "T", T) ||
        !take_f64(args[2], {n}, fn, "q_start", q0) || !tol.take(args[3], fn))
      return false;
    if (first_bad(q0.d(), n) >= 0) {
      PyErr_Format(PyExc_ValueError, "%s: q_start: not finite", fn);
      return false;
    }
    return true;
  }
};

// path_solutions(form, T (N, 4, 4), q_start (n,), tolerances, free_index, free_value) ->
// (S (N, MAX_SOLUTIONS, n), count (N,)): ik/path.hpp's solution sets of every target, a
// joint held at free_value where free_index >= 0 (rows past count[k]: zeros).
PyObject* py_path_solutions(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "path_solutions";
  PathArgs a;
  Arr S, counts;
  if (!a.take(fn, args, nargs, 6)) return nullptr;
  long n = a.F.n(), N = a.T.dim(0);
  if (!new_array({N, MAX_SOLUTIONS, n}, NPY_DOUBLE, S) || !new_array({N}, NPY_INT64, counts))
    return nullptr;
  std::fill(S.d(), S.d() + N * MAX_SOLUTIONS * n, 0.0);
  std::vector<long> count(N);
  bool done;
  {
    NoGil nogil(N >= 16);
    done = path_solution_sets(a.F.K, a.F.M, a.T.d(), N, a.q0.d(), a.F.lo.d(), a.F.hi.d(),
                              a.tol.tol_p, a.tol.tol_o, a.tol.position_only, a.free, a.v,
                              CHAIN_MIN_PARALLEL, S.d(), count.data());
  }
  if (!done) return out_of_memory(fn);
  std::copy(count.begin(), count.end(), counts.i64());
  return tuple_of({S.release(), counts.release()});
}

// closed_form_path(form, T (N, 4, 4), q_start (n,), tolerances, free_index, free_value,
// jump (n,)) -> Q (reached, n): continuous_path through path_solutions' sets, in one call (the
// sets never leave C++: for paths whose solutions no constraint filters).
PyObject* py_closed_form_path(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "closed_form_path";
  PathArgs a;
  Arr jump, Q;
  if (!a.take(fn, args, nargs, 7) || !take_f64(args[6], {a.F.n()}, fn, "jump", jump))
    return nullptr;
  long n = a.F.n(), N = a.T.dim(0);
  std::vector<double> out(N * n);
  long reached;
  {
    NoGil nogil(N >= 16);
    reached = closed_form_path(a.F.K, a.F.M, a.T.d(), N, a.q0.d(), a.F.lo.d(), a.F.hi.d(),
                               a.tol.tol_p, a.tol.tol_o, a.tol.position_only, a.free, a.v,
                               jump.d(), CHAIN_MIN_PARALLEL, out.data());
  }
  if (reached < 0) return out_of_memory(fn);
  if (!new_array({reached, n}, NPY_DOUBLE, Q)) return nullptr;
  std::copy(out.begin(), out.begin() + reached * n, Q.d());
  return Q.release();
}

// continuous_path(form, S (N, MAX_SOLUTIONS, n), count (N,), q_start (n,), jump (n,)) ->
// Q (reached, n): ik/path.hpp's continuous path through the solution sets (path_solutions',
// or a subset of them) from q_start within the form's lo, hi, each joint step within jump
// (inf: unbounded).
PyObject* py_continuous_path(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "continuous_path";
  Form F;
  Arr S, counts, q0, jump, Q;
  // the model and limits alone: no kernel runs here (a held free joint is in S already)
  if (!nargs_is(fn, nargs, 5) || !F.take_limits(args[0], fn)) return nullptr;
  long n = F.n();
  if (!take_model(F.items[1], n, fn, F.packed, F.M) ||
      !take_f64(args[1], {-1, MAX_SOLUTIONS, n}, fn, "S", S) ||
      !take(args[2], NPY_INT64, {S.dim(0)}, fn, "count", counts) ||
      !take_f64(args[3], {n}, fn, "q_start", q0) || !take_f64(args[4], {n}, fn, "jump", jump))
    return nullptr;
  if (first_bad(q0.d(), n) >= 0)
    return PyErr_Format(PyExc_ValueError, "%s: q_start: not finite", fn);
  long N = S.dim(0);
  std::vector<long> count(counts.i64(), counts.i64() + N);
  for (long k = 0; k < N; ++k)
    if (count[k] < 0 || count[k] > MAX_SOLUTIONS)
      return PyErr_Format(PyExc_ValueError, "%s: count[%ld] = %ld: expected 0 .. %ld", fn, k,
                          count[k], long(MAX_SOLUTIONS));
  std::vector<double> out(N * n);
  long reached;
  {
    NoGil nogil(N >= 16);
    reached = continuous_path(F.M, S.d(), count.data(), N, q0.d(), F.lo.d(), F.hi.d(),
                              jump.d(), out.data());
  }
  if (!new_array({reached, n}, NPY_DOUBLE, Q)) return nullptr;
  std::copy(out.begin(), out.begin() + reached * n, Q.d());
  return Q.release();
}

// first_off_line(packed, Q (K + 1, n), T (K + 1, 4, 4), floor_p, floor_o) -> the first step
// whose joint-space midpoint leaves the line (ik/path.hpp), or -1.
PyObject* py_first_off_line(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "first_off_line";
  Arr packed, Q, T;
  Model M;
  double floor_p, floor_o;
  if (!nargs_is(fn, nargs, 5) || !take_f64(args[1], {-1, -1}, fn, "Q", Q) ||
      !take_model(args[0], Q.dim(1), fn, packed, M) ||
      !take_f64(args[2], {Q.dim(0), 4, 4}, fn, "T", T) ||
      !take_double(args[3], fn, "floor_p", floor_p) ||
      !take_double(args[4], fn, "floor_o", floor_o))
    return nullptr;
  if (M.n > MAX_AXES) return PyErr_Format(PyExc_ValueError, "%s: %ld joints", fn, M.n);
  long k;
  {
    NoGil nogil(Q.dim(0) >= 16);
    k = first_off_line(M, Q.d(), T.d(), Q.dim(0), floor_p, floor_o);
  }
  return PyLong_FromLong(k);
}

}  // namespace

PyMethodDef ik_methods[] = {
    FAST(path_solutions, "(form, T (N, 4, 4), q_start, tolerances, free_index, free_value) -> "
                         "(S (N, MAX_SOLUTIONS, n), solutions per target (N,))"),
    FAST(closed_form_path, "(form, T (N, 4, 4), q_start, tolerances, free_index, free_value, "
                           "jump (n,)) -> Q (reached, n): continuous_path of path_solutions"),
    FAST(continuous_path, "(form, S (N, MAX_SOLUTIONS, n), count (N,), q_start, jump (n,)) -> "
                          "Q (reached, n)"),
    FAST(first_off_line, "(packed, Q (K + 1, n), T (K + 1, 4, 4), floor_p, floor_o) -> the "
                         "first step whose joint-space midpoint leaves the line, or -1"),
    FAST(candidates, "(kind, packed, T_0_end, seed[, free_index, free_value]) -> raw "
                     "closed-form joint vectors (k, n)"),
    FAST(solve, "(form (kind, packed, lo, hi, plan), T_0_end, seed, tolerances (tol_p, tol_o, "
                "position_only, farthest_from_limits, check_tol), free_index, free_value, "
                "solver) -> IKResult, None (no solution) or False (an argument to check first)"),
    FAST(set_ik_result, "(cls, SUCCESS, JOINT_LIMITS): the IKResult class solve() returns"),
    FAST(solutions, "(form, T_0_end, seed, tolerances[, free_index, free_value]) -> (Q, |e_p|, "
                    "|e_o|, within limits)"),
    FAST(free_search, "(form, T, seed, tolerances, free_index, values, budget) -> first value "
                      "index with a solution, -1 (none), -2 (out of time)"),
    FAST(solutions_batch, "(form, T (N, 4, 4), seeds (N or 1, n), tolerances, path) -> (Q (N, "
                          "n), found (N,), |e_p|, |e_o|, first bad target or -1)"),
    {nullptr, nullptr, 0, nullptr}};

int add_ik_constants(PyObject* m) {
  PyObject* rows = PyTuple_New(FAMILY_COUNT);
  if (!rows) return -1;
  for (long i = 0; i < FAMILY_COUNT; ++i) {
    const FamilyRow& f = FAMILY_TABLE[i];
    PyObject* row = Py_BuildValue("(sllssO)", f.name, i + 1, family_joints(i + 1), f.kinds,
                                  f.conditions, f.near ? Py_True : Py_False);
    if (!row) {
      Py_DECREF(rows);
      return -1;
    }
    PyTuple_SET_ITEM(rows, i, row);
  }
  if (PyModule_AddObject(m, "FAMILIES", rows) < 0) {
    Py_DECREF(rows);
    return -1;
  }
  Py_INCREF(&ik_result_base_type);
  auto* base = reinterpret_cast<PyObject*>(&ik_result_base_type);
  if (PyModule_AddObject(m, "IKResultBase", base) < 0) {
    Py_DECREF(&ik_result_base_type);
    return -1;
  }
  return PyModule_AddIntConstant(m, "MAX_SOLUTIONS", MAX_SOLUTIONS) < 0 ||
                 PyModule_AddObject(m, "LAMBDA_0", PyFloat_FromDouble(LAMBDA_0)) < 0
             ? -1
             : 0;
}

}  // namespace bind
}  // namespace dhk
