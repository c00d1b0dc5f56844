// The stream loop's area: the joint-state merger (joint_state.hpp), a robot's stream program
// and the rcl thread that runs it (stream_loop.hpp). Objects are capsules; the Python facade
// is dh_kinematics.kernels.stream_loop.
#include "bind/args.hpp"
#include "joint_state.hpp"
#ifdef DHK_WITH_RCL
#include "stream_loop.hpp"
#endif

#include <memory>

namespace dhk {
namespace bind {
namespace {

// A merger and the arrays its values and stamps live in (kept alive with it).
struct MergerBox {
  std::shared_ptr<Merger> merger;
  PyObject* q = nullptr;
  PyObject* stamps = nullptr;
};

const char* MERGER = "dh_kinematics.Merger";

void merger_free(PyObject* capsule) {
  auto* box = static_cast<MergerBox*>(PyCapsule_GetPointer(capsule, MERGER));
  if (!box) return;
  Py_XDECREF(box->q);
  Py_XDECREF(box->stamps);
  delete box;
}

MergerBox* merger_of(PyObject* o, const char* fn) {
  return box_of<MergerBox>(o, MERGER, fn, "merger: expected a merger");
}

bool utf8(PyObject* o, std::string_view& s, const char* fn, const char* what, Py_ssize_t i) {
  Py_ssize_t n;
  const char* c = PyUnicode_Check(o) ? PyUnicode_AsUTF8AndSize(o, &n) : nullptr;
  if (!c) {
    PyErr_Clear();
    PyErr_Format(PyExc_TypeError, "%s: %s[%zd]: expected a str", fn, what, i);
    return false;
  }
  s = std::string_view(c, static_cast<size_t>(n));
  return true;
}

// A sequence of floats into out (TypeError / ValueError as float() gives them).
bool floats(PyObject* o, std::vector<double>& out, const char* fn, const char* what) {
  PyObject* seq = PySequence_Fast(o, "expected a sequence of numbers");
  if (!seq) {
    prefix_error(fn, what);
    return false;
  }
  Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
  out.resize(static_cast<size_t>(n));
  for (Py_ssize_t i = 0; i < n; ++i) {
    out[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, i));
    if (out[i] == -1.0 && PyErr_Occurred()) {
      Py_DECREF(seq);
      prefix_error(fn, what);
      return false;
    }
  }
  Py_DECREF(seq);
  return true;
}

PyObject* string_list(const std::vector<std::string>& v) {
  PyObject* l = PyList_New(static_cast<Py_ssize_t>(v.size()));
  if (!l) return nullptr;
  for (size_t i = 0; i < v.size(); ++i) {
    PyObject* s = PyUnicode_DecodeUTF8(v[i].data(), static_cast<Py_ssize_t>(v[i].size()),
                                       "replace");
    if (!s) {
      Py_DECREF(l);
      return nullptr;
    }
    PyList_SET_ITEM(l, static_cast<Py_ssize_t>(i), s);
  }
  return l;
}

// (names, index {incoming: slot}, lower, upper, n_chain, mimic (M, 4): slot, leader,
// multiplier, offset, reset_after, q (v,), stamps (v,)) -> merger; q and stamps are written
// in place.
PyObject* py_merger(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "merger";
  Arr lower, upper, mimic;
  int64_t n_chain;
  double reset_after;
  if (!nargs_is(fn, nargs, 9)) return nullptr;
  PyObject* names = args[0];
  if (!PyList_Check(names) || !PyDict_Check(args[1]))
    return PyErr_Format(PyExc_TypeError, "%s: expected a list of names and a dict", fn);
  long v = static_cast<long>(PyList_GET_SIZE(names));
  if (!take_f64(args[2], {v}, fn, "lower", lower) || !take_f64(args[3], {v}, fn, "upper", upper) ||
      !take_int(args[4], fn, "n_chain", n_chain) || !take_f64(args[5], {-1, 4}, fn, "mimic", mimic) ||
      !take_double(args[6], fn, "reset_after", reset_after))
    return nullptr;
  for (int a = 7; a < 9; ++a) {
    auto* arr = reinterpret_cast<PyArrayObject*>(args[a]);
    if (!PyArray_Check(args[a]) || PyArray_TYPE(arr) != NPY_DOUBLE || PyArray_NDIM(arr) != 1 ||
        PyArray_DIM(arr, 0) != v || !PyArray_ISCARRAY(arr))
      return PyErr_Format(PyExc_ValueError, "%s: %s: expected a writable contiguous float64 "
                          "array of %ld values", fn, a == 7 ? "q" : "stamps", v);
  }
  if (n_chain < 0 || n_chain > v)
    return PyErr_Format(PyExc_ValueError, "%s: n_chain %lld outside 0..%ld", fn,
                        static_cast<long long>(n_chain), v);
  MergeModel m;
  m.n_chain = n_chain;
  m.reset_after = reset_after;
  m.lower.assign(lower.d(), lower.d() + v);
  m.upper.assign(upper.d(), upper.d() + v);
  for (long i = 0; i < v; ++i) {
    std::string_view s;
    if (!utf8(PyList_GET_ITEM(names, i), s, fn, "names", i)) return nullptr;
    m.names.emplace_back(s);
  }
  PyObject *key, *value;
  Py_ssize_t pos = 0;
  while (PyDict_Next(args[1], &pos, &key, &value)) {
    std::string_view s;
    if (!utf8(key, s, fn, "index", pos)) return nullptr;
    long slot = PyLong_AsLong(value);
    if (slot == -1 && PyErr_Occurred()) return nullptr;
    if (slot < 0 || slot >= v)
      return PyErr_Format(PyExc_ValueError, "%s: index: slot %ld outside 0..%ld", fn, slot, v - 1);
    m.index.emplace(std::string(s), slot);
  }
  for (long r = 0; r < mimic.dim(0); ++r) {
    const double* row = mimic.d() + 4 * r;
    long slot = static_cast<long>(row[0]), leader = static_cast<long>(row[1]);
    if (slot < 0 || slot >= v || leader < 0 || leader >= v)
      return PyErr_Format(PyExc_ValueError, "%s: mimic row %ld: slot or leader outside 0..%ld",
                          fn, r, v - 1);
    m.mimic.push_back({slot, leader, row[2], row[3]});
  }
  auto* box = new MergerBox;
  box->merger = std::make_shared<Merger>(
      std::move(m), static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(args[7]))),
      static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(args[8]))));
  Py_INCREF(args[7]);
  Py_INCREF(args[8]);
  box->q = args[7];
  box->stamps = args[8];
  PyObject* c = PyCapsule_New(box, MERGER, merger_free);
  if (!c) {
    Py_DECREF(args[7]);
    Py_DECREF(args[8]);
    delete box;
  }
  return c;
}

// (merger, names, positions, stamp, velocities) -> (accepted, reason, updated, unknown,
// out_of_limits, clock_reset, names_chain, chain velocity (n,) or None)
PyObject* py_merger_update(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "merger_update";
  double stamp;
  if (!nargs_is(fn, nargs, 5)) return nullptr;
  MergerBox* box = merger_of(args[0], fn);
  if (!box || !take_double(args[3], fn, "stamp", stamp)) return nullptr;
  PyObject* seq = PySequence_Fast(args[1], "names: expected a sequence of str");
  if (!seq) return nullptr;
  Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
  std::vector<std::string_view> names(static_cast<size_t>(n));
  for (Py_ssize_t i = 0; i < n; ++i)
    if (!utf8(PySequence_Fast_GET_ITEM(seq, i), names[i], fn, "names", i)) {
      Py_DECREF(seq);
      return nullptr;
    }
  std::vector<double> position, velocity;
  if (!floats(args[2], position, fn, "positions") ||
      !floats(args[4], velocity, fn, "velocities")) {
    Py_DECREF(seq);
    return nullptr;
  }
  MergeOutcome r;
  {
    std::lock_guard<std::mutex> g(box->merger->mutex());
    box->merger->update(names, position.data(), position.size(), stamp, velocity.data(),
                        velocity.size(), r);
  }
  Py_DECREF(seq);
  PyObject* updated = PyList_New(static_cast<Py_ssize_t>(r.updated.size()));
  if (!updated) return nullptr;
  for (size_t i = 0; i < r.updated.size(); ++i)
    PyList_SET_ITEM(updated, static_cast<Py_ssize_t>(i), PyLong_FromLong(r.updated[i]));
  PyObject* qd = Py_None;
  Py_INCREF(Py_None);
  if (r.has_velocity) {
    Arr a;
    if (!new_array({static_cast<npy_intp>(r.velocity.size())}, NPY_DOUBLE, a)) return nullptr;
    std::copy(r.velocity.begin(), r.velocity.end(), a.d());
    Py_DECREF(Py_None);
    qd = a.release();
  }
  return tuple_of({PyBool_FromLong(r.accepted),
                   PyUnicode_DecodeUTF8(r.reason.data(), static_cast<Py_ssize_t>(r.reason.size()),
                                        "replace"),
                   updated, string_list(r.unknown), string_list(r.out_of_limits),
                   PyBool_FromLong(r.clock_reset), PyBool_FromLong(r.names_chain), qd});
}

PyObject* py_merger_lock(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (!nargs_is("merger_lock", nargs, 2)) return nullptr;
  MergerBox* box = merger_of(args[0], "merger_lock");
  if (!box) return nullptr;
  if (PyObject_IsTrue(args[1])) {
    // the stream thread never takes the GIL: waiting with it cannot deadlock; release it
    // anyway so other Python threads run meanwhile
    Py_BEGIN_ALLOW_THREADS
    box->merger->mutex().lock();
    Py_END_ALLOW_THREADS
  } else {
    box->merger->mutex().unlock();
  }
  Py_RETURN_NONE;
}

// -- the stream program and loop -----------------------------------------------------------
#ifdef DHK_WITH_RCL
const char* PROGRAM = "dh_kinematics.StreamProgram";
const char* LOOP = "dh_kinematics.StreamLoop";

struct ProgramBox {
  std::shared_ptr<StreamProgram> program;
  PyObject* merger = nullptr;     // the merger capsule (its arrays)
};

void program_free(PyObject* c) {
  auto* box = static_cast<ProgramBox*>(PyCapsule_GetPointer(c, PROGRAM));
  if (!box) return;
  Py_XDECREF(box->merger);
  delete box;
}

struct LoopBox {
  std::unique_ptr<StreamLoop> loop;
  std::vector<PyObject*> programs;   // the programs the thread may still run (and their
                                     // mergers' arrays), alive until it no longer can
};

void loop_free(PyObject* c) {
  auto* box = static_cast<LoopBox*>(PyCapsule_GetPointer(c, LOOP));
  if (!box) return;
  if (box->loop) {
    Py_BEGIN_ALLOW_THREADS
    box->loop->stop();
    Py_END_ALLOW_THREADS
  }
  for (PyObject* p : box->programs) Py_DECREF(p);
  delete box;
}

LoopBox* loop_of(PyObject* o, const char* fn) {
  return box_of<LoopBox>(o, LOOP, fn, "expected a stream loop");
}

template <class T>
void copy_of(const Arr& a, std::vector<T>& out) {
  const T* p = static_cast<const T*>(PyArray_DATA(a.a));
  out.assign(p, p + a.size());
}

// None, or (bytes, row_at, rows, stamp_at, width)
bool take_patchable(PyObject* o, const char* fn, const char* name, Patchable& out) {
  if (o == Py_None) return true;
  PyObject* f[5];
  Arr at, rows, st;
  int64_t width;
  if (!take_items(o, 5, fn, name, f) || !PyBytes_Check(f[0]) ||
      !take(f[1], NPY_INT64, {-1}, fn, name, at) ||
      !take(f[2], NPY_INT64, {at.dim(0)}, fn, name, rows) ||
      !take(f[3], NPY_INT64, {-1}, fn, name, st) || !take_int(f[4], fn, name, width)) {
    if (!PyErr_Occurred()) PyErr_Format(PyExc_TypeError, "%s: %s: expected bytes", fn, name);
    return false;
  }
  const uint8_t* b = reinterpret_cast<const uint8_t*>(PyBytes_AS_STRING(f[0]));
  long size = static_cast<long>(PyBytes_GET_SIZE(f[0]));
  out.bytes.assign(b, b + size);
  copy_of(at, out.row_at);
  copy_of(rows, out.rows);
  copy_of(st, out.stamp_at);
  out.width = static_cast<long>(width);
  for (int64_t a : out.row_at)
    if (a < 0 || a + 8 * width > size)
      return PyErr_Format(PyExc_ValueError, "%s: %s: row at byte %lld outside %ld bytes", fn,
                          name, static_cast<long long>(a), size), false;
  for (int64_t a : out.stamp_at)
    if (a < 0 || a + 8 > size)
      return PyErr_Format(PyExc_ValueError, "%s: %s: stamp at byte %lld outside %ld bytes", fn,
                          name, static_cast<long long>(a), size), false;
  return true;
}

// (merger, packed or None, tf_joint (k,), tf_left, tf_right, tree_var, tree_kind,
// tree_motion, tree_origin, row_value (k + t,), frames [(parent, child)] * (k + t),
// (tf, poses, end_effector, twist) templates) -> program
PyObject* py_stream_program(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "stream_program";
  if (!nargs_is(fn, nargs, 12)) return nullptr;
  MergerBox* mbox = merger_of(args[0], fn);
  if (!mbox) return nullptr;
  auto p = std::make_shared<StreamProgram>();
  p->merger = mbox->merger;
  long v = static_cast<long>(mbox->merger->model().names.size());
  Arr packed, joint, left, right, tvar, tkind, tmotion, torigin, rv;
  if (args[1] != Py_None) {
    if (!take_f64(args[1], {-1}, fn, "packed", packed)) return nullptr;
    long n = (packed.size() - pack_size(0)) / ROW_SIZE;
    if (n < 1 || n > v || packed.size() != pack_size(n))
      return PyErr_Format(PyExc_ValueError, "%s: packed: not a model of 1..%ld joints", fn, v);
    copy_of(packed, p->packed);
    p->M = unpack(n, p->packed.data());
  }
  if (!take(args[2], NPY_INT64, {-1}, fn, "tf_joint", joint)) return nullptr;
  p->k = joint.dim(0);
  if (!take_f64(args[3], {p->k, 4, 4}, fn, "tf_left", left) ||
      !take_f64(args[4], {p->k, 4, 4}, fn, "tf_right", right) ||
      !take(args[5], NPY_INT64, {-1}, fn, "tree_var", tvar))
    return nullptr;
  p->t = tvar.dim(0);
  long kt = p->k + p->t;
  if (!take(args[6], NPY_INT64, {p->t}, fn, "tree_kind", tkind) ||
      !take_f64(args[7], {p->t, 5}, fn, "tree_motion", tmotion) ||
      !take_f64(args[8], {p->t, 4, 4}, fn, "tree_origin", torigin) ||
      !take(args[9], NPY_INT64, {kt}, fn, "row_value", rv))
    return nullptr;
  copy_of(joint, p->tf_joint);
  copy_of(left, p->tf_left);
  copy_of(right, p->tf_right);
  copy_of(tvar, p->tree_var);
  copy_of(tkind, p->tree_kind);
  copy_of(tmotion, p->tree_motion);
  copy_of(torigin, p->tree_origin);
  copy_of(rv, p->row_value);
  for (long r = 0; r < p->k; ++r)
    if (p->tf_joint[r] < 0 || p->tf_joint[r] >= p->M.n)
      return PyErr_Format(PyExc_ValueError, "%s: tf_joint[%ld] is not a joint index", fn, r);
  for (long r = 0; r < p->t; ++r)
    if (p->tree_var[r] < 0 || p->tree_var[r] >= v ||
        (p->tree_kind[r] != 0 && p->tree_kind[r] != 1))
      return PyErr_Format(PyExc_ValueError, "%s: tree row %ld: bad value index or kind", fn, r);
  for (long r = 0; r < kt; ++r)
    if (p->row_value[r] < 0 || p->row_value[r] >= v)
      return PyErr_Format(PyExc_ValueError, "%s: row_value[%ld] outside 0..%ld", fn, r, v - 1);
  if (!PyList_Check(args[10]) || PyList_GET_SIZE(args[10]) != kt)
    return PyErr_Format(PyExc_TypeError, "%s: frames: expected a list of %ld pairs", fn, kt);
  for (long r = 0; r < kt; ++r) {
    PyObject* pair[2];
    std::string_view a, b;
    if (!take_items(PyList_GET_ITEM(args[10], r), 2, fn, "frames", pair) ||
        !utf8(pair[0], a, fn, "frames", r) || !utf8(pair[1], b, fn, "frames", r))
      return nullptr;
    p->frames.emplace_back(std::string(a), std::string(b));
  }
  PyObject* t[4];
  if (!take_items(args[11], 4, fn, "templates", t) ||
      !take_patchable(t[0], fn, "tf", p->tf) || !take_patchable(t[1], fn, "poses", p->poses) ||
      !take_patchable(t[2], fn, "end_effector", p->ee) ||
      !take_patchable(t[3], fn, "twist", p->twist))
    return nullptr;
  p->m = p->M.n ? p->M.frames() - 1 : 0;
  p->has_poses = p->m > 0 && t[1] != Py_None && t[2] != Py_None && t[3] != Py_None;
  if ((kt && t[0] == Py_None))
    return PyErr_Format(PyExc_ValueError, "%s: templates: no /tf template for %ld rows", fn, kt);
  for (const Patchable* pt : {&p->tf, &p->poses, &p->ee})
    for (int64_t r : pt->rows)
      if (r < 0 || r >= std::max(kt, p->m))
        return PyErr_Format(PyExc_ValueError, "%s: templates: row %lld outside the values", fn,
                            static_cast<long long>(r));
  auto* box = new ProgramBox{p, args[0]};
  Py_INCREF(args[0]);
  PyObject* c = PyCapsule_New(box, PROGRAM, program_free);
  if (!c) {
    Py_DECREF(args[0]);
    delete box;
  }
  return c;
}

void* pointer(PyObject* o, const char* fn, const char* name) {
  void* p = PyLong_AsVoidPtr(o);
  if (!p && !PyErr_Occurred())
    PyErr_Format(PyExc_ValueError, "%s: %s: a null pointer", fn, name);
  return p;
}

// (context, subscription, guard condition, clock, (tf, poses, end_effector, twist) publishers:
// rcl pointers as ints, max_batch) -> a started loop
PyObject* py_stream_loop_start(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "stream_loop_start";
  int64_t max_batch;
  PyObject* pubs[4];
  if (!nargs_is(fn, nargs, 6) || !take_items(args[4], 4, fn, "publishers", pubs) ||
      !take_int(args[5], fn, "max_batch", max_batch))
    return nullptr;
  if (max_batch < 1 || max_batch > 100000)
    return PyErr_Format(PyExc_ValueError, "%s: max_batch %lld outside 1..100000", fn,
                        static_cast<long long>(max_batch));
  void* context = pointer(args[0], fn, "context");
  void* sub = context ? pointer(args[1], fn, "subscription") : nullptr;
  void* guard = sub ? pointer(args[2], fn, "guard") : nullptr;
  void* clock = guard ? pointer(args[3], fn, "clock") : nullptr;
  rcl_publisher_t* p[4] = {nullptr, nullptr, nullptr, nullptr};
  for (int i = 0; clock && i < 4; ++i)
    p[i] = static_cast<rcl_publisher_t*>(pointer(pubs[i], fn, "publishers"));
  if (PyErr_Occurred()) return nullptr;
  Rcl rcl;
  std::string missing = rcl.load();
  if (!missing.empty()) return PyErr_Format(PyExc_RuntimeError, "%s: %s", fn, missing.c_str());
  auto* box = new LoopBox;
  box->loop = std::make_unique<StreamLoop>(
      rcl, static_cast<rcl_context_t*>(context), static_cast<rcl_subscription_t*>(sub),
      static_cast<rcl_guard_condition_t*>(guard), static_cast<rcl_clock_t*>(clock), p,
      static_cast<long>(max_batch));
  std::string err = box->loop->start();
  if (!err.empty()) {
    delete box;
    return PyErr_Format(PyExc_RuntimeError, "%s: %s", fn, err.c_str());
  }
  PyObject* c = PyCapsule_New(box, LOOP, loop_free);
  if (!c) delete box;
  return c;
}

// (loop, program, publish_tf, publish_poses, ignore_timestamp, period_ns)
PyObject* py_stream_loop_set(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "stream_loop_set";
  StreamSettings s;
  if (!nargs_is(fn, nargs, 6)) return nullptr;
  LoopBox* box = loop_of(args[0], fn);
  auto* pbox = box ? box_of<ProgramBox>(args[1], PROGRAM, fn, "expected a stream program")
                   : nullptr;
  if (!pbox) return nullptr;
  if (!take_bool(args[2], fn, "publish_tf", s.publish_tf) ||
      !take_bool(args[3], fn, "publish_poses", s.publish_poses) ||
      !take_bool(args[4], fn, "ignore_timestamp", s.ignore_timestamp) ||
      !take_int(args[5], fn, "period_ns", s.period_ns))
    return nullptr;
  if (std::find(box->programs.begin(), box->programs.end(), args[1]) == box->programs.end()) {
    Py_INCREF(args[1]);
    box->programs.push_back(args[1]);
  }
  const StreamProgram* running = box->loop->set_program(pbox->program);
  box->loop->set_settings(s);
  // a robot changed a thousand times keeps two programs, not a thousand
  std::vector<PyObject*> keep;
  for (PyObject* c : box->programs) {
    auto* b = static_cast<ProgramBox*>(PyCapsule_GetPointer(c, PROGRAM));
    if (c == args[1] || b->program.get() == running)
      keep.push_back(c);
    else
      Py_DECREF(c);
  }
  box->programs.swap(keep);
  Py_RETURN_NONE;
}

// (loop) -> {taken, outputs, skipped, dropped, rejected, max_backlog, thread_id, failure}
PyObject* py_stream_loop_counts(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (!nargs_is("stream_loop_counts", nargs, 1)) return nullptr;
  LoopBox* box = loop_of(args[0], "stream_loop_counts");
  if (!box) return nullptr;
  StreamCounts& c = box->loop->counts;
  std::string failure = box->loop->failure();
  return Py_BuildValue("{s:L,s:L,s:L,s:L,s:L,s:L,s:l,s:s#}", "joint_states",
                       static_cast<long long>(c.taken.load()), "outputs",
                       static_cast<long long>(c.outputs.load()), "skipped",
                       static_cast<long long>(c.skipped.load()), "dropped",
                       static_cast<long long>(c.dropped.load()), "rejected",
                       static_cast<long long>(c.rejected.load()), "max_backlog",
                       static_cast<long long>(c.max_backlog.load()), "thread_id",
                       box->loop->thread_id(), "failure", failure.data(),
                       static_cast<Py_ssize_t>(failure.size()));
}

PyObject* py_stream_loop_notes(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (!nargs_is("stream_loop_notes", nargs, 1)) return nullptr;
  LoopBox* box = loop_of(args[0], "stream_loop_notes");
  return box ? string_list(box->loop->take_notes()) : nullptr;
}

// (loop): the caller has triggered the loop's guard condition; joins the thread.
PyObject* py_stream_loop_stop(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (!nargs_is("stream_loop_stop", nargs, 1)) return nullptr;
  LoopBox* box = loop_of(args[0], "stream_loop_stop");
  if (!box) return nullptr;
  Py_BEGIN_ALLOW_THREADS
  box->loop->stop();
  Py_END_ALLOW_THREADS
  Py_RETURN_NONE;
}

PyObject* py_stream_loop_request_stop(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (!nargs_is("stream_loop_request_stop", nargs, 1)) return nullptr;
  LoopBox* box = loop_of(args[0], "stream_loop_request_stop");
  if (!box) return nullptr;
  box->loop->request_stop();
  Py_RETURN_NONE;
}

// (frames [(parent, child)], rows, values (k, 7), sec, nanosec) -> the TFMessage's bytes
PyObject* py_tf_message_of_rows(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "tf_message_of_rows";
  Arr rows, values;
  int64_t sec, nanosec;
  if (!nargs_is(fn, nargs, 5) || !take(args[1], NPY_INT64, {-1}, fn, "rows", rows) ||
      !take_f64(args[2], {-1, VALUE_COLUMNS}, fn, "values", values) ||
      !take_int(args[3], fn, "sec", sec) || !take_int(args[4], fn, "nanosec", nanosec))
    return nullptr;
  if (!PyList_Check(args[0]) || PyList_GET_SIZE(args[0]) != values.dim(0))
    return PyErr_Format(PyExc_TypeError, "%s: frames: expected a list of %ld pairs", fn,
                        values.dim(0));
  std::vector<std::pair<std::string, std::string>> frames;
  for (long r = 0; r < values.dim(0); ++r) {
    PyObject* pair[2];
    std::string_view a, b;
    if (!take_items(PyList_GET_ITEM(args[0], r), 2, fn, "frames", pair) ||
        !utf8(pair[0], a, fn, "frames", r) || !utf8(pair[1], b, fn, "frames", r))
      return nullptr;
    frames.emplace_back(std::string(a), std::string(b));
  }
  std::vector<long> rs;
  for (long i = 0; i < rows.dim(0); ++i) {
    if (rows.i64()[i] < 0 || rows.i64()[i] >= values.dim(0))
      return PyErr_Format(PyExc_ValueError, "%s: rows[%ld] outside the values", fn, i);
    rs.push_back(static_cast<long>(rows.i64()[i]));
  }
  std::vector<uint8_t> out;
  tf_message_of_rows(frames, rs, values.d(), static_cast<int32_t>(sec),
                     static_cast<uint32_t>(nanosec), out);
  return PyBytes_FromStringAndSize(reinterpret_cast<const char*>(out.data()),
                                   static_cast<Py_ssize_t>(out.size()));
}
#endif

// (buffers, want_velocity) -> [(sec, nanosec, names, positions, velocities) or the error
// string] for each buffer, read in turn as the stream thread reads its messages: one names
// cache across them (the names are parsed again only when their bytes change)
PyObject* py_read_joint_states(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "read_joint_states";
  bool want_velocity;
  if (!nargs_is(fn, nargs, 2) || !take_bool(args[1], fn, "want_velocity", want_velocity))
    return nullptr;
  if (!PyList_Check(args[0]))
    return PyErr_Format(PyExc_TypeError, "%s: buffers: expected a list of bytes", fn);
  Py_ssize_t n = PyList_GET_SIZE(args[0]);
  PyObject* out = PyList_New(n);
  if (!out) return nullptr;
  JointStateView js;
  std::vector<uint8_t> names_copy;
  for (Py_ssize_t i = 0; i < n; ++i) {
    Py_buffer view;
    if (PyObject_GetBuffer(PyList_GET_ITEM(args[0], i), &view, PyBUF_SIMPLE) < 0) {
      Py_DECREF(out);
      return nullptr;
    }
    std::string error;
    bool ok = read_joint_state(static_cast<const uint8_t*>(view.buf),
                               static_cast<size_t>(view.len), want_velocity, js, names_copy,
                               error);
    PyBuffer_Release(&view);
    PyObject* item;
    if (!ok) {
      item = PyUnicode_FromString(error.c_str());
    } else {
      std::vector<std::string> names(js.names.begin(), js.names.end());
      Arr pos, vel;
      if (!new_array({static_cast<npy_intp>(js.position.size())}, NPY_DOUBLE, pos) ||
          !new_array({static_cast<npy_intp>(js.velocity.size())}, NPY_DOUBLE, vel)) {
        Py_DECREF(out);
        return nullptr;
      }
      std::copy(js.position.begin(), js.position.end(), pos.d());
      std::copy(js.velocity.begin(), js.velocity.end(), vel.d());
      item = tuple_of({PyLong_FromLong(js.sec), PyLong_FromUnsignedLong(js.nanosec),
                       string_list(names), pos.release(), vel.release()});
    }
    if (!item) {
      Py_DECREF(out);
      return nullptr;
    }
    PyList_SET_ITEM(out, i, item);
  }
  return out;
}

}  // namespace

PyMethodDef stream_loop_methods[] = {
    FAST(merger, "(names, index, lower, upper, n_chain, mimic (M, 4), reset_after, q, stamps) "
                 "-> merger"),
    FAST(merger_update, "(merger, names, positions, stamp, velocities) -> (accepted, reason, "
                        "updated, unknown, out_of_limits, clock_reset, names_chain, qd or None)"),
    FAST(merger_lock, "(merger, lock: bool): lock or unlock the merger's values"),
    FAST(read_joint_states, "(buffers, want_velocity) -> [(sec, nanosec, names, positions, "
                            "velocities) or error string], read in turn as the stream thread "
                            "does"),
#ifdef DHK_WITH_RCL
    FAST(stream_program, "(merger, packed, tf_joint, tf_left, tf_right, tree_var, tree_kind, "
                         "tree_motion, tree_origin, row_value, frames, templates) -> program"),
    FAST(stream_loop_start, "(context, subscription, guard, clock, publishers, max_batch) -> "
                            "loop"),
    FAST(stream_loop_set, "(loop, program, publish_tf, publish_poses, ignore_timestamp, "
                          "period_ns)"),
    FAST(stream_loop_counts, "(loop) -> dict of counts"),
    FAST(stream_loop_notes, "(loop) -> the warnings since the last call"),
    FAST(stream_loop_request_stop, "(loop): end the thread at its next wake-up"),
    FAST(stream_loop_stop, "(loop): end the thread and wait for it"),
    FAST(tf_message_of_rows, "(frames, rows, values (k, 7), sec, nanosec) -> TFMessage bytes"),
#endif
    {nullptr, nullptr, 0, nullptr}};

int add_stream_loop_constants(PyObject* m) {
#ifdef DHK_WITH_RCL
  return PyModule_AddIntConstant(m, "HAS_STREAM_LOOP", 1);
#else
  return PyModule_AddIntConstant(m, "HAS_STREAM_LOOP", 0);
#endif
}

}  // namespace bind
}  // namespace dhk
