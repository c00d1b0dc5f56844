// The stream area: the values the node streams and the patched messages (stream.hpp).
#include "bind/args.hpp"
#include "stream.hpp"

namespace dhk {
namespace bind {
namespace {

// The output layout's arguments args[0..7] (dh_kinematics.outputs' kernel_args): the chain's
// model from packed, or None for a tree without a chain; tf_joint (k,), tf_left, tf_right
// (k, 4, 4); the tree's t rows (tree_var, tree_kind, tree_motion (t, 5), tree_origin). The
// values vector has v entries (the chain's n first).
bool take_layout(PyObject* const* args, const char* fn, long v, Arr& packed, Model& M, Arr& joint,
                 Arr& left, Arr& right, Arr& tvar, Arr& tkind, Arr& tmotion, Arr& torigin) {
  if (args[0] != Py_None) {
    if (!take_f64(args[0], {-1}, fn, "packed", packed)) return false;
    long n = (packed.size() - pack_size(0)) / ROW_SIZE;
    if (n < 1 || n > v) {
      PyErr_Format(PyExc_ValueError, "%s: packed: %ld values is not a model of 1..%ld joints "
                   "(q has %ld values)", fn, packed.size(), v, v);
      return false;
    }
    if (!take_model(args[0], n, fn, packed, M)) return false;
  }
  if (!take(args[1], NPY_INT64, {-1}, fn, "tf_joint", joint)) return false;
  long k = joint.dim(0);
  if (!take_f64(args[2], {k, 4, 4}, fn, "tf_left", left) ||
      !take_f64(args[3], {k, 4, 4}, fn, "tf_right", right) ||
      !take(args[4], NPY_INT64, {-1}, fn, "tree_var", tvar))
    return false;
  long t = tvar.dim(0);
  if (!take(args[5], NPY_INT64, {t}, fn, "tree_kind", tkind) ||
      !take_f64(args[6], {t, 5}, fn, "tree_motion", tmotion) ||
      !take_f64(args[7], {t, 4, 4}, fn, "tree_origin", torigin))
    return false;
  for (long r = 0; r < k; ++r)
    if (joint.i64()[r] < 0 || joint.i64()[r] >= M.n) {
      PyErr_Format(PyExc_ValueError, "%s: tf_joint[%ld] = %lld is not a joint index 0..%ld",
                   fn, r, static_cast<long long>(joint.i64()[r]), M.n - 1);
      return false;
    }
  for (long r = 0; r < t; ++r) {
    if (tvar.i64()[r] < 0 || tvar.i64()[r] >= v) {
      PyErr_Format(PyExc_ValueError, "%s: tree_var[%ld] = %lld is not a value index 0..%ld",
                   fn, r, static_cast<long long>(tvar.i64()[r]), v - 1);
      return false;
    }
    if (tkind.i64()[r] != 0 && tkind.i64()[r] != 1) {
      PyErr_Format(PyExc_ValueError, "%s: tree_kind[%ld] = %lld is not 0 (revolute) or 1 "
                   "(prismatic)", fn, r, static_cast<long long>(tkind.i64()[r]));
      return false;
    }
  }
  return true;
}

// q (v,) or a batch Q (N, v): the values of one joint state, or of each of N (in parallel);
// outputs (k + t, 7), (m - 1, 7) or (N, k + t, 7), (N, m - 1, 7). The layout's arguments as
// take_layout's.
PyObject* py_stream_values(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "stream_values";
  Arr q, packed, joint, left, right, tf, poses, tvar, tkind, tmotion, torigin, qd, twist;
  Model M{0, nullptr, false, nullptr, false};
  if ((nargs != 9 && nargs != 10) || !convert(args[0], NPY_DOUBLE, fn, "q", q)) {
    if (nargs != 9 && nargs != 10)
      PyErr_Format(PyExc_TypeError, "%s() takes 9 or 10 arguments (%zd given)", fn, nargs);
    return nullptr;
  }
  if (q.ndim() != 1 && q.ndim() != 2)
    return PyErr_Format(PyExc_ValueError, "%s: q: expected shape (v,) or (N, v), got %d "
                        "dimensions", fn, q.ndim());
  bool batch = q.ndim() == 2;
  long N = batch ? q.dim(0) : 1, v = q.dim(q.ndim() - 1);
  if (!take_layout(args + 1, fn, v, packed, M, joint, left, right, tvar, tkind, tmotion,
                   torigin))
    return nullptr;
  long k = joint.dim(0), t = tvar.dim(0);
  // the chain's joint velocities (N, n) or (n,): the end frame's twist, from the same FK
  bool with_twist = nargs == 10 && args[9] != Py_None;
  if (with_twist) {
    if (M.n == 0) return PyErr_Format(PyExc_ValueError, "%s: qd: no chain to move", fn);
    bool shaped = batch ? take_f64(args[9], {N, M.n}, fn, "qd", qd)
                        : take_f64(args[9], {M.n}, fn, "qd", qd);
    if (!shaped ||
        !(batch ? new_array({N, 6}, NPY_DOUBLE, twist) : new_array({6}, NPY_DOUBLE, twist)))
      return nullptr;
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
                      T + VALUE_COLUMNS * kt * j, P + VALUE_COLUMNS * m * j,
                      with_twist ? qd.d() + M.n * j : nullptr,
                      with_twist ? twist.d() + 6 * j : nullptr);
    });
  }
  if (!ok) return out_of_memory(fn);
  if (with_twist) return tuple_of({tf.release(), poses.release(), twist.release()});
  return tuple_of({tf.release(), poses.release()});
}

// (values (v,), the layout's arguments, parent (L,), row (L,), fixed (L, 4, 4)) -> (L, 4, 4):
// every link's pose in the root (stream.hpp link_poses).
PyObject* py_link_poses(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "link_poses";
  Arr q, packed, joint, left, right, tvar, tkind, tmotion, torigin, parent, row, fixed, out;
  Model M{0, nullptr, false, nullptr, false};
  if (!nargs_is(fn, nargs, 12) || !take_f64(args[0], {-1}, fn, "values", q)) return nullptr;
  long v = q.dim(0);
  if (!take_layout(args + 1, fn, v, packed, M, joint, left, right, tvar, tkind, tmotion,
                   torigin) ||
      !take(args[9], NPY_INT64, {-1}, fn, "parent", parent))
    return nullptr;
  long L = parent.dim(0), k = joint.dim(0), t = tvar.dim(0);
  if (!take(args[10], NPY_INT64, {L}, fn, "row", row) ||
      !take_f64(args[11], {L, 4, 4}, fn, "fixed", fixed))
    return nullptr;
  for (long i = 1; i < L; ++i)
    if (parent.i64()[i] < 0 || parent.i64()[i] >= i || row.i64()[i] >= k + t)
      return PyErr_Format(PyExc_ValueError, "%s: link %ld: parent %lld (must be 0..%ld) or "
                          "row %lld (must be below %ld)", fn, i,
                          static_cast<long long>(parent.i64()[i]), i - 1,
                          static_cast<long long>(row.i64()[i]), k + t);
  if (L < 1 || !new_array({L, 4, 4}, NPY_DOUBLE, out)) return nullptr;
  TreeRows rows{t, tvar.i64(), tkind.i64(), tmotion.d(), torigin.d()};
  link_poses(q.d(), M, joint.i64(), k, left.d(), right.d(), rows, parent.i64(), row.i64(),
             fixed.d(), L, out.d());
  return out.release();
}

// -- pre-serialized messages ---------------------------------------------------------------

PyObject* py_patched(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "patched";
  Arr tmpl, row_at, rows, values, stamp_at;
  int64_t sec, nanosec;
  if (!nargs_is(fn, nargs, 7) || !take(args[0], NPY_UINT8, {-1}, fn, "template", tmpl) ||
      !take(args[1], NPY_INT64, {-1}, fn, "row_at", row_at) ||
      !take(args[2], NPY_INT64, {row_at.dim(0)}, fn, "rows", rows) ||
      !take_f64(args[3], {-1, -1}, fn, "values", values) ||
      !take(args[4], NPY_INT64, {-1}, fn, "stamp_at", stamp_at) ||
      !take_int(args[5], fn, "sec", sec) || !take_int(args[6], fn, "nanosec", nanosec))
    return nullptr;
  long size = tmpl.size(), width = values.dim(1);
  for (long i = 0; i < row_at.dim(0); ++i) {
    int64_t at = row_at.i64()[i], r = rows.i64()[i];
    if (at < 0 || at + 8 * width > size || r < 0 || r >= values.dim(0))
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
  patch(tmpl.u8(), size, row_at.i64(), rows.i64(), row_at.dim(0), values.d(), width,
        stamp_at.i64(), stamp_at.dim(0), sec, nanosec,
        reinterpret_cast<uint8_t*>(PyBytes_AS_STRING(out)));
  return out;
}

}  // namespace

PyMethodDef stream_methods[] = {
    FAST(stream_values, "(q (v,) or (N, v), packed or None, tf_joint, tf_left, tf_right, "
                        "tree_var, tree_kind, tree_motion, tree_origin[, qd (n,) or (N, n)]) "
                        "-> (tf (k + t, 7), poses (m - 1, 7)[, twist (6,)]), with a leading N "
                        "for a batch"),
    FAST(link_poses, "(values (v,), packed or None, tf_joint, tf_left, tf_right, tree_var, "
                     "tree_kind, tree_motion, tree_origin, parent (L,), row (L,), fixed "
                     "(L, 4, 4)) -> every link's pose in the root (L, 4, 4)"),
    FAST(patched, "(template, row_at, rows, values (k, w), stamp_at, sec, nanosec) -> bytes: "
                  "w doubles per row"),
    {nullptr, nullptr, 0, nullptr}};

int add_stream_constants(PyObject* m) {
  return PyModule_AddIntConstant(m, "VALUE_COLUMNS", VALUE_COLUMNS);
}

}  // namespace bind
}  // namespace dhk
