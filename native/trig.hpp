// The closed-form IK kernels' arithmetic over lanes: atan2, sin and cos within 1 ulp, and
// the exact rounding the 2 pi shifts use, each one formula for a double or four at once.
//
// libm's atan2 and sincos are calls the compiler cannot see into or overlap, and they were
// most of a closed-form solution's time (about 80 % of the UR kernel's candidates). These
// are the textbook constructions with fdlibm's minimax coefficients (Sun Microsystems,
// 1993: "Permission to use, copy, modify, and distribute this software is freely granted,
// provided that this notice is preserved"), rearranged so that each call is one straight
// line of arithmetic: range reduction by selects instead of branches, one division in
// atan2. Their error against the correctly rounded value is at most 1 ulp over the domain
// the kernels use (test_native_trig.py measures it against libm on millions of arguments);
// arguments outside it (|x| >= 2^19 pi/2 for sin / cos, zero, huge, tiny, infinite or NaN
// arguments for atan2) go to libm. The kernels queue their atan2 arguments and take them
// four at a time (atan2_n); the batch's FK check takes its sines and cosines the same way
// (sincos_n). Public FK, the transforms, the numerical solver and solve_ik's checks keep
// libm.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace dhk {
namespace trig {

// Both forms of each function are one template over the lane type: double (masks bool) or
// V4 (four doubles, masks M4), so the vector results are the scalar ones bit for bit. GCC's
// vector extension lowers V4 to AVX2 or to pairs of SSE2 instructions (the same IEEE
// operations: -ffp-contract=off keeps out FMA, so no CPU changes a result).
typedef double V4 __attribute__((vector_size(32)));
typedef decltype(V4{} < V4{}) M4;                      // what comparisons give
#define DHK_INLINE inline __attribute__((always_inline))

template <class V> DHK_INLINE V splat(double c) { return V{} + c; }
template <> DHK_INLINE double splat<double>(double c) { return c; }

// a where m, else b, by bit masks: compilers turn ?: on doubles into branches, which random
// arguments mispredict.
DHK_INLINE double sel(bool m, double a, double b) {
  uint64_t ua, ub, mm = -static_cast<uint64_t>(m);
  std::memcpy(&ua, &a, sizeof a);
  std::memcpy(&ub, &b, sizeof b);
  uint64_t u = (ua & mm) | (ub & ~mm);
  std::memcpy(&a, &u, sizeof a);
  return a;
}
DHK_INLINE V4 sel(M4 m, V4 a, V4 b) { return m ? a : b; }

constexpr uint64_t SIGN = 0x8000000000000000ULL;
DHK_INLINE double bits_xor(double x, uint64_t b) {
  uint64_t u;
  std::memcpy(&u, &x, sizeof x);
  u ^= b;
  std::memcpy(&x, &u, sizeof x);
  return x;
}
// x with its sign flipped where m; |x|; x with y's sign; whether x's sign bit is set.
DHK_INLINE double negate_if(bool m, double x) {
  return bits_xor(x, static_cast<uint64_t>(m) << 63);
}
DHK_INLINE V4 negate_if(M4 m, V4 x) { return (V4)((M4)x ^ (m & (int64_t)SIGN)); }
DHK_INLINE double abs_of(double x) { return std::fabs(x); }
DHK_INLINE V4 abs_of(V4 x) { return (V4)((M4)x & (int64_t)~SIGN); }
DHK_INLINE double copysign_of(double x, double y) { return std::copysign(x, y); }
DHK_INLINE V4 copysign_of(V4 x, V4 y) {
  return (V4)(((M4)x & (int64_t)~SIGN) | ((M4)y & (int64_t)SIGN));
}
DHK_INLINE bool sign_of(double x) { return std::signbit(x); }
DHK_INLINE M4 sign_of(V4 x) { return (M4)x < 0; }
DHK_INLINE bool and_not(bool a, bool b) { return a && !b; }
DHK_INLINE M4 and_not(M4 a, M4 b) { return a & ~b; }
// std::min and std::max, lane by lane, with their results at NaN and signed zeros.
DHK_INLINE double min_of(double a, double b) { return std::min(a, b); }
DHK_INLINE double max_of(double a, double b) { return std::max(a, b); }
DHK_INLINE V4 min_of(V4 a, V4 b) { return sel(b < a, b, a); }
DHK_INLINE V4 max_of(V4 a, V4 b) { return sel(a < b, b, a); }
DHK_INLINE bool all_of(M4 m) { return (m[0] & m[1] & m[2] & m[3]) != 0; }

}  // namespace trig

// Exact std::nearbyint (default rounding: to nearest, ties to even), std::floor and std::ceil
// without a library call (x86-64's baseline has no rounding instruction): adding and
// subtracting 2^52 drops the fraction (|x| < 2^52; larger doubles are integers).
// No branch either (random seeds make branches unpredictable): the sign is put back after.
// Lane types as trig's: double or trig::V4.
template <class V> DHK_INLINE V round_even(V x) {
  constexpr double B = 4503599627370496.0;     // for |x| >= 2^52 the sum and difference are exact
  return trig::copysign_of((trig::abs_of(x) + B) - B, x);
}
template <class V> DHK_INLINE V floor_of(V x) {
  V r = round_even(x);
  return r - trig::sel(r > x, trig::splat<V>(1.0), trig::splat<V>(0.0));
}
template <class V> DHK_INLINE V ceil_of(V x) {
  V r = round_even(x);
  return r + trig::sel(r < x, trig::splat<V>(1.0), trig::splat<V>(0.0));
}

namespace trig {

// atan on |z| < 7/16: z + z^3 P(z^2), fdlibm's aT[] (s_atan.c). The constants here are
// fdlibm's bit patterns, written as hexadecimal floating literals (exact).
constexpr double AT0 = 0x1.555555555550dp-2, AT1 = -0x1.999999998ebc4p-3,
             AT2 = 0x1.24924920083ffp-3, AT3 = -0x1.c71c6fe231671p-4,
             AT4 = 0x1.745cdc54c206ep-4, AT5 = -0x1.3b0f2af749a6dp-4,
             AT6 = 0x1.10d66a0d03d51p-4, AT7 = -0x1.dde2d52defd9ap-5,
             AT8 = 0x1.97b4b24760debp-5, AT9 = -0x1.2b4442c6a6c2fp-5,
             AT10 = 0x1.0ad3ae322da11p-6;
// atan c (hi, lo) for c = 1/2, 1 (fdlibm's atanhi, atanlo); pi/2 and pi as hi + lo.
constexpr double ATAN_HALF_HI = 4.63647609000806093515e-01,
                 ATAN_HALF_LO = 2.26987774529616870924e-17,
                 PIO4_HI = 7.85398163397448278999e-01, PIO4_LO = 3.06161699786838301793e-17,
                 PIO2_HI = 1.57079632679489655800e+00, PIO2_LO = 6.12323399573676603587e-17,
                 PI_HI = 3.14159265358979311600e+00, PI_LO = 1.22464679914735317723e-16;

// atan2(y, x) where |x|, |y| are within 2^-1000 .. 2^1000 (the callers check). With t =
// min(|x|, |y|) / max(|x|, |y|) in [0, 1], atan t is reduced to |z| < 7/16 by atan t =
// atan c + atan((t - c) / (1 + c t)) for c = 0, 1/2 or 1 (as fdlibm's atan), z formed from |x|
// and |y| in one division; then the octant: |atan2| = r, pi/2 - r, pi/2 + r (x < 0) or pi - r
// (x < 0), one rounding of base + (+-r + lo), and y's sign.
template <class V> DHK_INLINE V atan2_core(V y, V x) {
  V ax = abs_of(x), ay = abs_of(y), zero = splat<V>(0.0), one = splat<V>(1.0);
  auto swap = ay > ax;
  V num = sel(swap, ax, ay), den = sel(swap, ay, ax);
  auto half = 16 * num >= 7 * den, whole = 16 * num >= 11 * den;     // c >= 1/2, c = 1
  // z = (t - c) / (1 + c t) = (num - c den) / (den + c num), doubled for c = 1/2
  V two = sel(and_not(half, whole), splat<V>(2.0), one), has = sel(half, one, zero);
  V z = (two * num - has * den) / (two * den + has * num);
  V s = z * z, w = s * s;
  V s1 = s * (AT0 + w * (AT2 + w * (AT4 + w * (AT6 + w * (AT8 + w * AT10)))));
  V s2 = w * (AT1 + w * (AT3 + w * (AT5 + w * (AT7 + w * AT9))));
  V hi = sel(whole, splat<V>(PIO4_HI), sel(half, splat<V>(ATAN_HALF_HI), zero));
  V lo = sel(whole, splat<V>(PIO4_LO), sel(half, splat<V>(ATAN_HALF_LO), zero));
  V r = hi - ((z * (s1 + s2) - lo) - z);                        // atan t, in [0, pi/4]
  auto neg = sign_of(x);
  V base_hi = sel(swap, splat<V>(PIO2_HI), sel(neg, splat<V>(PI_HI), zero));
  V base_lo = sel(swap, splat<V>(PIO2_LO), sel(neg, splat<V>(PI_LO), zero));
  return copysign_of(base_hi + (negate_if(swap != neg, r) + base_lo), y);
}

// Whether atan2_core serves (y, x): also false for NaN. Zeros, infinities and extreme
// ratios are rare; libm keeps its rules for them.
template <class V> DHK_INLINE auto atan2_in_domain(V y, V x) {
  V ax = abs_of(x), ay = abs_of(y);
  return (ax <= 0x1p+1000) & (ay <= 0x1p+1000) & ((ax >= 0x1p-1000) | (ay >= 0x1p-1000));
}

// atan2(y, x), within 1 ulp.
inline double atan2(double y, double x) {
  return atan2_in_domain(y, x) ? atan2_core(y, x) : std::atan2(y, x);
}

// sin and cos on [-pi/4, pi/4] of x + y (y the reduction's tail): fdlibm's k_sin.c and
// FreeBSD's k_cos.c (Bruce Evans' form, no branch).
constexpr double S1 = -0x1.5555555555549p-3, S2 = 0x1.111111110f8a6p-7,
             S3 = -0x1.a01a019c161d5p-13, S4 = 0x1.71de357b1fe7dp-19,
             S5 = -0x1.ae5e68a2b9cebp-26, S6 = 0x1.5d93a5acfd57cp-33;
constexpr double C1 = 0x1.555555555554cp-5, C2 = -0x1.6c16c16c15177p-10,
             C3 = 0x1.a01a019cb1590p-16, C4 = -0x1.27e4f809c52adp-22,
             C5 = 0x1.1ee9ebdb4b1c4p-29, C6 = -0x1.8fae9be8838d4p-37;

template <class V> DHK_INLINE V kernel_sin(V x, V y) {
  V z = x * x, w = z * z, v = z * x;
  V r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
  return x - ((z * (0.5 * y - v * r) - y) - v * S1);
}

template <class V> DHK_INLINE V kernel_cos(V x, V y) {
  V z = x * x, w = z * z;
  V r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
  V hz = 0.5 * z, v = 1.0 - hz;
  return v + (((1.0 - v) - hz) + (z * r - x * y));
}

// 2/pi and pi/2 in three 33-bit parts plus a tail (fdlibm's e_rem_pio2.c): k * part is exact
// for |k| < 2^20, so x - k pi/2 keeps 118 bits of pi/2, enough at every double below 2^19
// pi/2 (the worst case, closest to a multiple of pi/2, loses 61).
constexpr double INV_PIO2 = 0x1.45f306dc9c883p-1,
             PIO2_1 = 0x1.921fb54400000p+0, PIO2_2 = 0x1.0b4611a600000p-34,
             PIO2_2T = 0x1.3198a2e037073p-69, PIO2_3 = 0x1.3198a2e000000p-69,
             PIO2_3T = 0x1.b839a252049c1p-104;
constexpr double SINCOS_LIMIT = 0x1p19 * 1.5707963267948966;

DHK_INLINE long long quadrant(double k) { return static_cast<long long>(k) & 3; }
DHK_INLINE M4 quadrant(V4 k) { return __builtin_convertvector(k, M4) & 3; }

// sin x and cos x for |x| < SINCOS_LIMIT: x = k pi/2 + (r0 + r1), |r0 + r1| <= pi/4, then
// the quadrant k mod 4 picks (+-sin r, +-cos r).
template <class V> DHK_INLINE void sincos_core(V x, V& s, V& c) {
  V k = round_even(x * INV_PIO2);
  V r = x - k * PIO2_1;
  V w = k * PIO2_2, t = r;
  r = t - w;
  w = k * PIO2_2T - ((t - r) - w);
  t = r;
  V w3 = k * PIO2_3;
  r = t - w3;
  w = k * PIO2_3T - ((t - r) - w3);
  V r0 = r - w, r1 = (r - r0) - w;
  V sr = kernel_sin(r0, r1), cr = kernel_cos(r0, r1);
  auto q = quadrant(k);
  auto odd = (q & 1) != 0;
  s = negate_if((q & 2) != 0, sel(odd, cr, sr));
  c = negate_if(((q + 1) & 2) != 0, sel(odd, sr, cr));
}

// sin x and cos x, within 1 ulp.
inline void sincos(double x, double& s, double& c) {
  if (std::fabs(x) < SINCOS_LIMIT) {
    sincos_core(x, s, c);
  } else {                                                     // also NaN and infinities
    s = std::sin(x);
    c = std::cos(x);
  }
}

// |(x, y)| without std::hypot's guard against overflow and underflow (a call, and a fifth
// of a closed form's time): the kernels' lengths are metres and unit-vector components,
// far from 1e154 and 1e-154. Within 1 ulp of hypot.
inline double norm2(double x, double y) { return std::sqrt(x * x + y * y); }

// Four lanes at a time, on AVX2 where the CPU has it (chosen once, at load, through an ifunc:
// glibc's x86-64 Linux), else SSE2 (or the target's own vector instructions).
// (A build may define DHK_CLONES itself: empty for the baseline instructions alone.)
#ifndef DHK_CLONES
#if defined(__x86_64__) && defined(__GLIBC__) && (defined(__GNUC__) || defined(__clang__))
#define DHK_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define DHK_CLONES
#endif
#endif

// Elements i .. i + 3 of an array of n, `stride` doubles apart (a table's column), as four
// lanes: read one by one (the callers mostly just stored them one by one, and a wide load of
// narrower stores still in the store buffer waits for them to drain), padded with `pad` past
// the end; put_lanes writes back those within the array.
DHK_INLINE V4 lanes(const double* p, long i, long n, double pad, long stride = 1) {
  const double* e = p + i * stride;
  if (i + 4 <= n) return V4{e[0], e[stride], e[2 * stride], e[3 * stride]};
  double f[4];
  for (long j = 0; j < 4; ++j) f[j] = i + j < n ? e[j * stride] : pad;
  return V4{f[0], f[1], f[2], f[3]};
}
DHK_INLINE void put_lanes(double* p, long i, long n, V4 v, long stride = 1) {
  for (long j = 0; j < 4 && i + j < n; ++j) p[(i + j) * stride] = v[j];
}

// out[i] = atan2(y[i], x[i]) for i < n, as atan2 (bit for bit).
DHK_CLONES inline void atan2_n(const double* y, const double* x, double* out, long n) {
  for (long i = 0; i < n; i += 4) {
    V4 vy = lanes(y, i, n, 1.0), vx = lanes(x, i, n, 1.0);
    if (all_of(atan2_in_domain(vy, vx)))
      put_lanes(out, i, n, atan2_core(vy, vx));
    else
      for (long j = i; j < i + 4 && j < n; ++j) out[j] = atan2(y[j], x[j]);
  }
}

// s, c = sin x, cos x of each lane, as sincos (bit for bit): sincos_core on all four where
// they are within SINCOS_LIMIT, else lane by lane.
DHK_INLINE void sincos_lanes(V4 x, V4& s, V4& c) {
  if (all_of(abs_of(x) < SINCOS_LIMIT)) {
    sincos_core(x, s, c);
    return;
  }
  for (int l = 0; l < 4; ++l) {
    double sl, cl;
    sincos(x[l], sl, cl);
    s[l] = sl;
    c[l] = cl;
  }
}

// s[i], c[i] = sin x[i], cos x[i] for i < n, as sincos (bit for bit).
DHK_CLONES inline void sincos_n(const double* x, double* s, double* c, long n) {
  for (long i = 0; i < n; i += 4) {
    V4 vs, vc;
    sincos_lanes(lanes(x, i, n, 0.0), vs, vc);
    put_lanes(s, i, n, vs);
    put_lanes(c, i, n, vc);
  }
}

}  // namespace trig
}  // namespace dhk
