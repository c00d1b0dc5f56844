// The Paden-Kahan subproblems SP1-SP4 (axes are unit vectors through the origin) and the
// deferred atan2 they queue their angles in: written once, every axis-form family is built
// on them (ik/family/).
#pragma once

#include <cstring>

#include "ik/axes.hpp"

namespace dhk {

// Deferred atan2: a kernel queues each angle's atan2 arguments, solves the whole queue in one
// trig::atan2_n, then reads its angles as offset + si ang_i + sj ang_j (phi +- acos c, a + pi,
// ...: the same roundings as adding the angles at once). Its cosines and sines come from the
// same sides, so no angle is needed before the end. One queue per kernel call, its slots the
// same in every lane (V = double: one target; trig::V4: four, ik/lanes.hpp).
constexpr long MAX_DEFERRED = 48;
template <class V> struct Atan2Lanes {
  static constexpr int L = Lanes<V>::n;
  V Y[MAX_DEFERRED], X[MAX_DEFERRED];
  double ang[MAX_DEFERRED * L];
  long m = 0;
  long add(V y, V x) {
    Y[m] = y;
    X[m] = x;
    return m++;
  }
  void run() {                          // padded to whole blocks of four
    long w = L == 1 ? (m + 3) / 4 * 4 : m;
    for (long i = m; i < w; ++i) Y[i] = X[i] = to_lanes<V>(1.0);
    trig::atan2_n(reinterpret_cast<const double*>(Y), reinterpret_cast<const double*>(X), ang,
                  w * L);
  }
  // a slot of (y, x) where ok, else (1, 1) (in atan2_core's domain): a lane that does not use
  // the angle; one target's slot is read only where ok, so its arguments go in as they are
  long add_where(MaskOf<V> ok, V y, V x) {
    if constexpr (L == 1) return add(y, x);
    V one = to_lanes<V>(1.0);
    return add(trig::sel(ok, y, one), trig::sel(ok, x, one));
  }
  double at(long i, int t) const { return ang[L * i + t]; }
  V all(long i) const {                 // slot i's angle in every lane
    V v;
    std::memcpy(&v, ang + L * i, sizeof v);
    return v;
  }
};
using Atan2Queue = Atan2Lanes<double>;

// (no member initializers: tables of them are built per target and filled as solved)
struct Lazy {
  long i, j;                           // queue slots, or -1
  double si, sj, offset;
  template <class Q> double of(const Q& A, int t = 0) const {   // (+ 0.0 changes only -0.0)
    double v = offset + si * (i >= 0 ? A.at(i, t) : 0.0);
    return j >= 0 ? v + sj * A.at(j, t) : v;
  }
};
inline Lazy lazy(long i, long j = -1, double si = 1.0, double sj = 1.0, double offset = 0.0) {
  return Lazy{i, j, si, sj, offset};
}
inline Lazy known(double v) { return lazy(-1, -1, 1.0, 1.0, v); }

// A queued angle of each lane: its slot and (cos, sin), or, where `fixed`, `value` (a free
// angle at a singular configuration).
template <class V> struct AngleOf {
  long slot;
  CosSin<V> cs;
  MaskOf<V> fixed;
  V value;
  double at(const Atan2Lanes<V>& A, int t) const {
    return lane(fixed, t) ? get(value, t) : A.at(slot, t);
  }
  V angle(const Atan2Lanes<V>& A) const {
    return slot < 0 ? value : trig::sel(fixed, value, A.all(slot));
  }
};

// The two angles phi +- acos c of each lane where ok[0] (the second where ok[1]: c != 1,
// else they coincide), phi = atan2(y, x) in slot `phi` (or the constant `offset` where phi <
// 0), with their (cos, sin).
template <class V> struct PairOf {
  long phi, acos;
  double offset;
  CosSin<V> cs[2];
  MaskOf<V> ok[2];
  double at(const Atan2Lanes<V>& A, int j, int t) const {
    double a = A.at(acos, t), p = phi >= 0 ? A.at(phi, t) : offset;
    return p + (j == 0 ? a : -a);
  }
  V angle(const Atan2Lanes<V>& A, int j) const {
    V a = A.all(acos), p = phi >= 0 ? A.all(phi) : to_lanes<V>(offset);
    return p + (j == 0 ? a : -a);
  }
};

// The rows of R candidates, values V (R, N) where ok[r], into each lane's table Q[t] (rows of
// n <= N: the first n values), their number into k[t]: rows in order, lanes apart.
template <class V, int R, int N>
DHK_INLINE void emit_rows(const MaskOf<V>* ok, const V (*values)[N], long n, double* const Q[],
                          long* k) {
  constexpr int L = Lanes<V>::n;
  const double* x = reinterpret_cast<const double*>(values);   // (R, N, L)
  int b[R];
  for (int r = 0; r < R; ++r) b[r] = bits(ok[r]);
  for (int t = 0; t < L; ++t) {
    long kt = 0;
    for (int r = 0; r < R; ++r) {
      if (!((b[r] >> t) & 1)) continue;
      double* q = Q[t] + n * kt++;
#pragma GCC unroll 8
      for (int i = 0; i < N; ++i)         // of fixed length: not a library memcpy per row
        if (i < n) q[i] = x[(r * N + i) * L + t];
    }
    k[t] = kt;
  }
}

// cs of each lane's angle where m, lane by lane (a free angle at a singular configuration:
// rare).
template <class V> DHK_INLINE void cs_where(MaskOf<V> m, V angle, CosSin<V>& cs) {
  for (int t = 0; t < Lanes<V>::n; ++t)
    if (lane(m, t)) {
      CS e = cs_of(get(angle, t));
      at(cs.c, t) = e.c;
      at(cs.s, t) = e.s;
    }
}

// The angle atan2(y, x) with its (cos, sin), or `fallback` where `fixed` (a free angle at a
// singular configuration: the sides are too short to turn).
template <class V>
DHK_INLINE AngleOf<V> angle_of_sides(V y, V x, MaskOf<V> fixed, V fallback, Atan2Lanes<V>& A) {
  AngleOf<V> a;
  a.fixed = fixed;
  a.value = fallback;
  a.slot = -1;
  if (Lanes<V>::n == 1 && lane(fixed, 0)) {          // one target: no slot for it
    CS e = cs_of(get(fallback, 0));
    a.cs = {to_lanes<V>(e.c), to_lanes<V>(e.s)};
    return a;
  }
  V inv = 1.0 / sqrt_of(x * x + y * y);
  a.slot = A.add_where(not_of(fixed), y, x);
  a.cs = {x * inv, y * inv};
  cs_where(fixed, fallback, a.cs);
  return a;
}

// SP1 from the parts pp and qp of p and q across k: the angle turning p about k onto q;
// `fallback` (fixed) where either is too short to turn (the angle is free there).
template <class V>
DHK_INLINE AngleOf<V> sp1_lanes(const Vec3<V>& pp, const Vec3<V>& qp, const Vec& k, V fallback,
                                Atan2Lanes<V>& A) {
  MaskOf<V> fixed = (dot(pp, pp) < ROUND_OFF_SQ) | (dot(qp, qp) < ROUND_OFF_SQ);
  return angle_of_sides(dot(k, cross(pp, qp)), dot(pp, qp), fixed, fallback, A);
}

// Clamp a cosine that rounding pushed just past +-1; false (the mask) where it is really out
// of range. With an ideal arm's `slack` (Chain::reach, plan.hpp), a cosine within it of +-1
// is moved to +-(1 - slack): the ideal arm's fold (an elbow straight, a wrist centre at the
// edge of reach) is not the real arm's, and a start on each side of it lets Newton find the
// real arm's two solutions there, or neither where it does not reach.
template <class V> DHK_INLINE MaskOf<V> cosine_lanes(V& c, double slack) {
  MaskOf<V> ok = (c <= 1.0 + slack) & (c >= -1.0 - slack);    // NaN: out of range
  if (slack > EPS)
    c = trig::sel(trig::abs_of(c) > 1.0 - slack, trig::copysign_of(to_lanes<V>(1.0 - slack), c),
                  c);
  else
    c = trig::min_of(to_lanes<V>(1.0), trig::max_of(to_lanes<V>(-1.0), c));
  return ok;
}
inline bool cosine(double& c, double slack = EPS) { return cosine_lanes(c, slack); }

// The angles phi +- acos(c) where ok (the second also where `two`), phi in slot `phi` or,
// where phi < 0, the constant `offset`; its (cos, sin) (cp, sp), sa = sin(acos c).
template <class V>
DHK_INLINE PairOf<V> pair_at(long phi, double offset, V cp, V sp, V c, V sa, MaskOf<V> ok,
                             MaskOf<V> two, Atan2Lanes<V>& A) {
  PairOf<V> P;
  P.phi = phi;
  P.offset = offset;
  P.ok[0] = ok;
  P.ok[1] = ok & two;
  P.acos = A.add_where(ok, sa, c);                                   // acos c = atan2(sin, c)
  P.cs[0] = {cp * c - sp * sa, sp * c + cp * sa};
  P.cs[1] = {cp * c + sp * sa, sp * c - cp * sa};
  return P;
}

// Both angles phi +- acos(c), phi = atan2(y, x) and r = |(x, y)|, where ok (one where c = 1:
// acos c = 0).
template <class V>
DHK_INLINE PairOf<V> pair_lanes(V y, V x, V r, V c, MaskOf<V> ok, Atan2Lanes<V>& A) {
  if (Lanes<V>::n == 1 && !lane(ok, 0)) {             // one target: no slots for it
    PairOf<V> P;
    P.ok[0] = P.ok[1] = ok;
    return P;
  }
  V one = to_lanes<V>(1.0), zero = to_lanes<V>(0.0);
  MaskOf<V> some = r > 0.0;
  V inv = 1.0 / r;
  long phi = A.add_where(ok, y, x);
  return pair_at(phi, 0.0, trig::sel(some, x * inv, one), trig::sel(some, y * inv, zero), c,
                 sqrt_of((1 - c) * (1 + c)), ok, c != 1.0, A);
}

// SP3: t with |rot(k, t) p - q| = d; 0-2 per lane.
template <class V, class P, class Q>
DHK_INLINE PairOf<V> sp3_lanes(const Vec3<P>& p, const Vec3<Q>& q, const Vec& k, V d,
                               Atan2Lanes<V>& A, double slack = EPS) {
  auto pp = perp(p, k);
  auto qp = perp(q, k);
  V np = to_lanes<V>(norm(pp)), nq = to_lanes<V>(norm(qp)), dk = to_lanes<V>(dot(k, p - q));
  V c = (np * np + nq * nq + dk * dk - d * d) / (2.0 * np * nq);
  MaskOf<V> ok = (np >= ROUND_OFF) & (nq >= ROUND_OFF);
  ok = ok & cosine_lanes(c, slack);
  V y = to_lanes<V>(dot(k, cross(pp, qp))), x = to_lanes<V>(dot(pp, qp));
  return pair_lanes(y, x, sqrt_of(x * x + y * y), c, ok, A);
}

// SP4: t with h . rot(k, t) p = d; 0-2 per lane. rot(k, t) p = (k . p) k + cos t p_perp +
// sin t k x p.
template <class V, class H>
DHK_INLINE PairOf<V> sp4_lanes(const Vec3<H>& h, const Vec& p, const Vec& k, V d,
                               Atan2Lanes<V>& A, double slack = EPS) {
  V a = to_lanes<V>(dot(h, perp(p, k))), b = to_lanes<V>(dot(h, cross(k, p)));
  V R = sqrt_of(a * a + b * b);
  V c = (d - dot(k, p) * dot(h, k)) / R;
  MaskOf<V> ok = R >= ROUND_OFF;
  ok = ok & cosine_lanes(c, slack);
  return pair_lanes(b, a, R, c, ok, A);
}

// The two links' angles (first, second about their axes' common direction) that put r_c at
// (X, Y) from r_a across h, where `on`: the elbow beta = second + dalpha by the law of
// cosines (both signs), the first from the direction to the point less the second link's
// lean; the first is `free` (fixed) where the point is on the first axis.
template <class V> struct TwoLinkAngles {
  PairOf<V> beta;
  AngleOf<V> psi;
  long lean;
  MaskOf<V> far;
};

template <class V>
DHK_INLINE TwoLinkAngles<V> two_links_lanes(const TwoLinks& T, V X, V Y, V free, MaskOf<V> on,
                                            double reach, Atan2Lanes<V>& A) {
  TwoLinkAngles<V> R;
  V D2 = X * X + Y * Y, ce = (D2 - T.sum_l2) * T.inv_2l1l2;
  MaskOf<V> ok = on & cosine_lanes(ce, reach);
  R.beta = pair_at(-1, 0.0, to_lanes<V>(1.0), to_lanes<V>(0.0), ce, sqrt_of((1 - ce) * (1 + ce)),
                   ok, ce != 1.0, A);
  R.far = D2 >= ROUND_OFF_SQ;
  R.psi.fixed = not_of(R.far);
  R.psi.value = free;
  R.psi.slot = A.add_where(ok, Y, X);
  R.lean = A.add_where(ok, T.l2 * R.beta.cs[0].s, T.l1 + T.l2 * ce);
  return R;
}

// The first and second angles of elbow branch c (0: beta >= 0) after the queue ran.
template <class V>
DHK_INLINE void two_links_angles(const TwoLinks& T, const TwoLinkAngles<V>& R,
                                 const Atan2Lanes<V>& A, int c, V& first, V& second) {
  V l = A.all(R.lean);
  first = trig::sel(R.far, R.psi.angle(A) - T.alpha1 - (c == 0 ? l : -l), R.psi.value);
  second = R.beta.angle(A, c) - T.dalpha;
}

// A family kernel written for lanes, K<double>, called for one target: its candidates into Q
// (rows of C.n), their number returned.
template <void (*K)(const Chain&, const MotionOf<double>&, const double* const[], double* const[],
                    long*)>
inline long one_target(const Chain& C, const Motion& G, const double* seed, double* Q) {
  long k;
  const double* seeds[1] = {seed};
  double* rows[1] = {Q};
  K(C, G, seeds, rows, &k);
  return k;
}

// A family kernel written for lanes (name##_lanes<V>): its entry points, name##_four for four
// targets (the batch's, with the instructions the CPU has: the lanes' motion G = T M^-1 is
// formed here, from the end frames T and the plan's chain Cm, and inverted for a kernel on
// the chain read from the end) and name for one.
#define DHK_LANES_ENTRY_POINTS(name)                                                        \
  DHK_CLONES inline void name##_four(const Chain& C, const Chain& Cm, bool reversed,         \
                                     const double* const T[4], const double* const seed[4],  \
                                     double* const Q[4], long* k) {                          \
    MotionOf<trig::V4> G = motion_of_lanes<trig::V4>(Cm, T);                                 \
    name##_lanes<trig::V4>(C, reversed ? reversed_motion(G) : G, seed, Q, k);                \
  }                                                                                          \
  inline long name(const Chain& C, const Motion& G, const double* seed, double* Q) {         \
    return one_target<name##_lanes<double>>(C, G, seed, Q);                                  \
  }

// One target's angles of a pair as the scalar kernels keep them: Lazy t and cs, their number.
inline int pair_rows(const PairOf<double>& P, Lazy t[2], CS cs[2]) {
  int m = 0;
  for (int j = 0; j < 2; ++j)
    if (P.ok[j]) {
      t[m] = lazy(P.phi, P.acos, 1.0, j == 0 ? 1.0 : -1.0, P.offset);
      cs[m++] = P.cs[j];
    }
  return m;
}

// SP1 of one target (sp1_lanes), from the parts across k or from p and q; eager: the angle.
inline Lazy sp1_across(const Vec& pp, const Vec& qp, const Vec& k, double fallback,
                       Atan2Queue& A, CS& cs) {
  AngleOf<double> a = sp1_lanes(pp, qp, k, fallback, A);
  cs = a.cs;
  return a.fixed ? known(fallback) : lazy(a.slot);
}

inline Lazy sp1_defer(const Vec& p, const Vec& q, const Vec& k, double fallback,
                      Atan2Queue& A, CS& cs) {
  return sp1_across(perp(p, k), perp(q, k), k, fallback, A, cs);
}

inline double sp1(const Vec& p, const Vec& q, const Vec& k, double fallback, CS* cs = nullptr) {
  Atan2Queue A;
  CS own;
  Lazy t = sp1_defer(p, q, k, fallback, A, cs ? *cs : own);
  A.run();
  return t.of(A);
}

// The angles of a deferred pair into t.
inline int pair_of(int m, const Lazy L[2], const Atan2Queue& A, double t[2]) {
  for (int j = 0; j < m; ++j) t[j] = L[j].of(A);
  return m;
}

// The eager form of a subproblem's deferred pair (defer(A, L, cs) -> their number): angles
// into t.
template <class Defer> inline int pair_now(Defer defer, double t[2]) {
  Atan2Queue A;
  Lazy L[2];
  CS cs[2];
  int m = defer(A, L, cs);
  A.run();
  return pair_of(m, L, A, t);
}

// SP2: (t1, t2) with rot(k1, t1) rot(k2, t2) p = q, k1 and k2 not parallel; 0-2 pairs per
// lane (ok[j]), where `use`. The middle vector c = rot(k2, t2) p = rot(k1, -t1) q has k1 . c =
// k1 . q, k2 . c = k2 . p and |c| = |p|: c = a k1 + b k2 + g (k1 x k2). t1 = fallback1 where
// c lies along k1. With an ideal arm's `slack` (cosine_lanes'), g^2 within slack |p|^2 / |k1 x
// k2|^2 of 0 gives a start on each side of the fold (g^2 = that bound).
template <class V> struct Sp2Of {
  AngleOf<V> t1[2], t2[2];
  MaskOf<V> ok[2];
};

template <class V>
DHK_INLINE Sp2Of<V> sp2_lanes(const Vec3<V>& p, const Vec3<V>& q, const Vec& k1, const Vec& k2,
                              V fallback1, MaskOf<V> use, Atan2Lanes<V>& A,
                              double slack = EPS) {
  using trig::max_of;
  Sp2Of<V> S;
  double k12 = dot(k1, k2);
  Vec n = cross(k1, k2);
  double nn = dot(n, n);
  S.ok[0] = S.ok[1] = no_lanes<V>();
  if (nn < SINGULAR_SIN_SQ) return S;
  double inv = 1.0 / nn;
  V k1q = dot(k1, q), k2p = dot(k2, p), pp = dot(p, p), zero = to_lanes<V>(0.0);
  V a = (k1q - k12 * k2p) * inv, b = (k2p - k12 * k1q) * inv;
  V g2 = (pp - a * a - b * b - 2.0 * a * b * k12) * inv;
  MaskOf<V> ok = use;
  if (slack > EPS) {
    V fold = slack * pp * inv;
    ok = ok & (g2 >= -fold);
    g2 = max_of(g2, fold);
  }
  ok = ok & (g2 >= -EPS * max_of(to_lanes<V>(1.0), pp));
  V g = sqrt_of(max_of(zero, g2));
  S.ok[0] = ok;
  S.ok[1] = ok & (g > 0.0);
  // the parts across the axes: of p (k_2) and q (k_1) once; c's from k_2 . c = k_2 . p and
  // k_1 . c = k_1 . q
  Vec3<V> p2 = p - k2p * k2, q1 = q - k1q * k1;
  for (int j = 0; j < 2; ++j) {
    if (Lanes<V>::n == 1 && !lane(S.ok[j], 0)) continue;   // one target: no slots for it
    Vec3<V> c = a * k1 + b * k2 + (j == 0 ? g : -g) * n;
    S.t2[j] = sp1_lanes(p2, c - k2p * k2, k2, zero, A);
    S.t1[j] = sp1_lanes(c - k1q * k1, q1, k1, fallback1, A);
  }
  return S;
}

// SP3 of one target (sp3_lanes): its angles' number (scara's).
inline int sp3_defer(const Vec& p, const Vec& q, const Vec& k, double d, Atan2Queue& A,
                     Lazy t[2], CS cs[2], double slack = EPS) {
  return pair_rows(sp3_lanes(p, q, k, d, A, slack), t, cs);
}

inline int sp3(const Vec& p, const Vec& q, const Vec& k, double d, double t[2]) {
  return pair_now([&](Atan2Queue& A, Lazy* L, CS* cs) { return sp3_defer(p, q, k, d, A, L, cs); },
                  t);
}

}  // namespace dhk
