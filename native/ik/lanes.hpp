// What a closed-form kernel needs to be written once for one target (V = double, masks bool)
// and for four (V = trig::V4, masks trig::M4): each lane runs the same IEEE operations in the
// same order (no FMA: -ffp-contract=off), so the four-lane instantiation gives each target
// the one-lane answer bit for bit; the lanes only share the instructions (the kernels'
// arithmetic is latency-bound: square roots and divisions in chains).
#pragma once

#include <cmath>
#include <type_traits>

#include "trig.hpp"

namespace dhk {

template <class V> struct Lanes;
template <> struct Lanes<double> { static constexpr int n = 1; };
template <> struct Lanes<trig::V4> { static constexpr int n = 4; };

template <class V> using MaskOf = decltype(V{} < V{});

DHK_INLINE double sqrt_of(double x) { return std::sqrt(x); }
DHK_INLINE trig::V4 sqrt_of(trig::V4 x) {
  return trig::V4{std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3])};
}
// sqrt(x^2 + y^2), as trig::norm2 (not hypot)
template <class V> DHK_INLINE V norm2_of(V x, V y) { return sqrt_of(x * x + y * y); }

// A mask's lanes as bits (lane t: bit t), and lane t of a mask: from the bits, not by
// indexing the vector (which stores it to memory and reads one element back).
DHK_INLINE int bits(bool m) { return m; }
DHK_INLINE int bits(trig::M4 m) { return int((m[0] & 1) | (m[1] & 2) | (m[2] & 4) | (m[3] & 8)); }
DHK_INLINE bool lane(bool m, int) { return m; }
DHK_INLINE bool lane(trig::M4 m, int t) { return (bits(m) >> t) & 1; }
DHK_INLINE bool not_of(bool m) { return !m; }
DHK_INLINE trig::M4 not_of(trig::M4 m) { return ~m; }
DHK_INLINE bool any_of(bool m) { return m; }
DHK_INLINE bool any_of(trig::M4 m) { return (m[0] | m[1] | m[2] | m[3]) != 0; }
DHK_INLINE double& at(double& v, int) { return v; }
DHK_INLINE double& at(trig::V4& v, int t) { return v[t]; }
DHK_INLINE double get(double v, int) { return v; }
DHK_INLINE double get(trig::V4 v, int t) { return v[t]; }

// x in every lane (x itself where it has the lanes' type already); -0.0 stays -0.0.
template <class V, class X> DHK_INLINE V to_lanes(X x) {
  if constexpr (std::is_same<V, X>::value)
    return x;
  else
    return V{x, x, x, x};
}

// A mask with every lane set, and one with none.
template <class V> DHK_INLINE MaskOf<V> all_lanes() { return to_lanes<V>(0.0) == 0.0; }
template <class V> DHK_INLINE MaskOf<V> no_lanes() { return to_lanes<V>(0.0) != 0.0; }

// Element e of the lanes' arrays T[0 .. lanes - 1] (4 x 4 transforms, seeds, ...).
template <class V> DHK_INLINE V element(const double* const T[], int e);
template <> DHK_INLINE double element<double>(const double* const T[], int e) { return T[0][e]; }
template <> DHK_INLINE trig::V4 element<trig::V4>(const double* const T[], int e) {
  return trig::V4{T[0][e], T[1][e], T[2][e], T[3][e]};
}

// An angle by its cosine and sine, one pair per lane, so that a rotation by an angle just
// solved for (from the atan2 arguments) or used several times costs no trigonometric call.
template <class V> struct CosSin {
  V c, s;
  CosSin operator-() const { return {c, -s}; }
};

}  // namespace dhk
