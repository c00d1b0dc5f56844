// The collision area: the bounding-sphere test of the collision scene (spheres.hpp).
#include <algorithm>
#include <vector>

#include "bind/args.hpp"
#include "spheres.hpp"

namespace dhk {
namespace bind {
namespace {

// (links (L, 4, 4), link_of (m,), local (m, 4, 4), centre (m, 3), fixed_centre (w, 3),
// radius (m + w,), pairs (P, 2), padding) -> (M (m, 4, 4), near (K, 2))
PyObject* py_near_pairs(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  const char* fn = "near_pairs";
  Arr links, link_of, local, centre, fixed, radius, pairs, M, near;
  double padding;
  if (!nargs_is(fn, nargs, 8) || !take_f64(args[0], {-1, 4, 4}, fn, "links", links) ||
      !take(args[1], NPY_INT64, {-1}, fn, "link_of", link_of))
    return nullptr;
  long L = links.dim(0), m = link_of.dim(0);
  if (!take_f64(args[2], {m, 4, 4}, fn, "local", local) ||
      !take_f64(args[3], {m, 3}, fn, "centre", centre) ||
      !take_f64(args[4], {-1, 3}, fn, "fixed_centre", fixed))
    return nullptr;
  long w = fixed.dim(0);
  if (!take_f64(args[5], {m + w}, fn, "radius", radius) ||
      !take(args[6], NPY_INT64, {-1, 2}, fn, "pairs", pairs) ||
      !take_double(args[7], fn, "padding", padding))
    return nullptr;
  for (long s = 0; s < m; ++s)
    if (link_of.i64()[s] < 0 || link_of.i64()[s] >= L)
      return PyErr_Format(PyExc_ValueError, "%s: link_of[%ld] = %lld is not a link 0..%ld", fn,
                          s, static_cast<long long>(link_of.i64()[s]), L - 1);
  long P = pairs.dim(0);
  for (long e = 0; e < 2 * P; ++e)
    if (pairs.i64()[e] < 0 || pairs.i64()[e] >= m + w)
      return PyErr_Format(PyExc_ValueError, "%s: pairs: shape %lld is not 0..%ld", fn,
                          static_cast<long long>(pairs.i64()[e]), m + w - 1);
  std::vector<double> centres(3 * m);
  std::vector<int64_t> kept(2 * P);
  if (!new_array({m, 4, 4}, NPY_DOUBLE, M)) return nullptr;
  long K = near_pairs(links.d(), link_of.i64(), local.d(), centre.d(), m, fixed.d(),
                      radius.d(), pairs.i64(), P, padding, M.d(), centres.data(), kept.data());
  if (!new_array({K, 2}, NPY_INT64, near)) return nullptr;
  std::copy(kept.begin(), kept.begin() + 2 * K, near.i64());
  return tuple_of({M.release(), near.release()});
}

}  // namespace

PyMethodDef collision_methods[] = {
    FAST(near_pairs, "(links (L, 4, 4), link_of (m,), local (m, 4, 4), centre (m, 3), "
                     "fixed_centre (w, 3), radius (m + w,), pairs (P, 2), padding) -> (M "
                     "(m, 4, 4), near (K, 2)): the carried shapes' poses and the pairs whose "
                     "bounding spheres come within padding"),
    {nullptr, nullptr, 0, nullptr}};

}  // namespace bind
}  // namespace dhk
