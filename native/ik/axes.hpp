// The closed forms in axis form: the chain as joint axes and points at q = 0 (the
// product-of-exponentials form of the FK of eq. 3.3), prepared once per arm (Chain), the
// chain read from the end, and the target as the motion G = T M^-1 the joints must produce.
//
// Independent of how the table is written (standard or modified DH, signs of alpha, theta
// and d offsets, base and tool transforms): only where the axes are matters. The families
// (which axes intersect or are parallel) are recognised in dh_kinematics.ik.families; a
// kernel (ik/family/) assumes its family's structure and returns raw candidates, which
// ik/analytic.hpp's solutions() checks with FK like every closed form.
#pragma once

#include <array>
#include <new>
#include <type_traits>
#include <utility>

#include "ik/numeric.hpp"
#include "ik/lanes.hpp"
#include "tolerances.hpp"

namespace dhk {

// 3-vectors of one value per lane: V = double for one target, trig::V4 for four (the
// kernels of ik/family/ written once for both, as ik/lanes.hpp describes). The operations
// take any two element types (a chain's constant double vectors with a target's lanes).
template <class V> using Vec3 = std::array<V, 3>;
using Vec = Vec3<double>;
template <class A, class B> using Mul = decltype(A{} * B{});
template <class A, class B> DHK_INLINE Vec3<Mul<A, B>> operator+(const Vec3<A>& a, const Vec3<B>& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
template <class A, class B> DHK_INLINE Vec3<Mul<A, B>> operator-(const Vec3<A>& a, const Vec3<B>& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
template <class S, class A> DHK_INLINE Vec3<Mul<S, A>> operator*(S s, const Vec3<A>& a) {
  return {s * a[0], s * a[1], s * a[2]};
}
template <class A, class B> DHK_INLINE Mul<A, B> dot(const Vec3<A>& a, const Vec3<B>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
template <class A, class B> DHK_INLINE Vec3<Mul<A, B>> cross(const Vec3<A>& a, const Vec3<B>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
template <class A> DHK_INLINE A norm(const Vec3<A>& a) { return sqrt_of(dot(a, a)); }
template <class A, class B> DHK_INLINE Vec3<Mul<A, B>> perp(const Vec3<A>& a, const Vec3<B>& k) {
  return a - dot(a, k) * k;                                    // across unit k
}

using CS = CosSin<double>;
inline CS cs_of(double t) { return {std::cos(t), std::sin(t)}; }

// Rodrigues (eq. 2.46): p rotated by the angle (c, s) about the unit axis k through the origin.
template <class K, class C, class P>
DHK_INLINE auto rotate(const Vec3<K>& k, CosSin<C> a, const Vec3<P>& p) {
  return a.c * p + a.s * cross(k, p) + ((1.0 - a.c) * dot(k, p)) * k;
}
inline Vec rotate(const Vec& k, double t, const Vec& p) { return rotate(k, cs_of(t), p); }

// A unit vector across the unit vector k.
inline Vec across(const Vec& k) {
  Vec e = std::fabs(k[0]) < 0.9 ? Vec{1.0, 0.0, 0.0} : Vec{0.0, 1.0, 0.0};
  Vec v = perp(e, k);
  return (1.0 / norm(v)) * v;
}

// 3 x 3 row-major rotations
template <class V> struct RotOf {
  V m[9];
  template <class B> DHK_INLINE Vec3<Mul<V, B>> operator*(const Vec3<B>& v) const {
    return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
            m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
  }
  template <class B> DHK_INLINE Vec3<Mul<V, B>> t(const Vec3<B>& v) const {   // R^T v
    return {m[0] * v[0] + m[3] * v[1] + m[6] * v[2], m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
            m[2] * v[0] + m[5] * v[1] + m[8] * v[2]};
  }
};
using Rot = RotOf<double>;

// Two links turning about parallel axes (direction h) through points r_a, r_b, the second
// carrying the point r_c: Spong Example 3.1 in the plane across h (basis e_1, e_2), prepared
// once per chain. The links' vectors r_b - r_a (length l1, angle alpha1) and r_c - r_b
// (length l2, angle alpha1 + dalpha) at q = 0.
struct TwoLinks {
  double l1, l2, sum_l2, inv_2l1l2, alpha1, dalpha;
};

inline TwoLinks two_links_of(const Vec e[2], const Vec& ra, const Vec& rb, const Vec& rc) {
  TwoLinks T;
  double L1[2], L2[2];
  for (int i = 0; i < 2; ++i) {
    L1[i] = dot(e[i], rb - ra);
    L2[i] = dot(e[i], rc - rb);
  }
  T.l1 = std::sqrt(L1[0] * L1[0] + L1[1] * L1[1]);
  T.l2 = std::sqrt(L2[0] * L2[0] + L2[1] * L2[1]);
  T.sum_l2 = T.l1 * T.l1 + T.l2 * T.l2;
  T.inv_2l1l2 = 1.0 / (2.0 * T.l1 * T.l2);          // inf for a link of length 0: no solution
  T.alpha1 = std::atan2(L1[1], L1[0]);
  T.dalpha = std::atan2(L2[1], L2[0]) - T.alpha1;
  return T;
}

// A point x turned back by joint 1 and read in the plane across axes 2.. (direction h_2,
// basis e_1, e_2), from r_2: (g_1^-1 x - r_2) . e_i = o_i + k_i (h_1 . w) + cos q_1 (w . P_i) +
// sin q_1 (w . B_i), w = x - r_1 (eq. 2.46: rot(h_1, q_1) e_i = k_i h_1 + cos q_1 P_i + sin q_1
// B_i, k_i = h_1 . e_i, P_i the part of e_i across h_1, B_i = h_1 x e_i), prepared once per
// chain: the families whose axes 2 and 3 (and 4) are parallel (a planar 2R problem after q_1).
struct AcrossAxis2 {
  Vec e[2], P[2], B[2];
  double k[2], o[2];
};

// w = x - r_1's parts that do not depend on q_1 (one target's or four lanes').
template <class V> struct InPlane {
  V k, c[2], s[2];
};

template <class V>
DHK_INLINE InPlane<V> in_plane(const AcrossAxis2& P, const Vec& h1, const Vec3<V>& w) {
  return {dot(w, h1), {dot(w, P.P[0]), dot(w, P.P[1])}, {dot(w, P.B[0]), dot(w, P.B[1])}};
}

// (g_1^-1 x - r_2) . e_i into U (q_1 at (cos, sin) c1).
template <class V>
DHK_INLINE void plane_point(const AcrossAxis2& P, const InPlane<V>& w, CosSin<V> c1, V* U) {
  for (int i = 0; i < 2; ++i) U[i] = P.o[i] + P.k[i] * w.k + c1.c * w.c[i] + c1.s * w.s[i];
}

constexpr long MAX_AXES = 8;
constexpr long MAX_SOLUTIONS = 8;   // rows of a candidate table

// dst[0..n) = src[0..n), n <= MAX_AXES, in a loop of fixed length: a library memcpy per
// candidate row otherwise.
inline void copy_row(const double* src, long n, double* dst) {
#pragma GCC unroll 8
  for (long i = 0; i < MAX_AXES; ++i)
    if (i < n) dst[i] = src[i];
}

// Joint axes at q = 0 in frame 0: direction h_i, a point r_i on it (the joint's frame origin),
// and the end frame M (tool included).
struct Chain {
  long n;
  Vec h[MAX_AXES], r[MAX_AXES];
  bool prismatic[MAX_AXES];
  double M[16];
  // zyz[w]: axes w, w + 1, w + 2 are revolute, h_w and h_{w+2} parallel (sign sigma[w]) and
  // both perpendicular to h_{w+1} (to rounding), so that wrist w is solved as ZYZ angles.
  bool zyz[MAX_AXES];
  double sigma[MAX_AXES];
  // wrist_matrix's wrist bases at joint 4, wl = B_l and wb = B_r of L = B_l^T W B_r. For a ZYZ
  // wrist both are (h_5 x h_4, h_5, h_4); for another (GeneralWrist) B_l = (x_4, y_4, h_4)
  // and B_r = (x_6, y_6, h_6), y_i the unit h_5 across h_i and x_i = y_i x h_i.
  Vec wl[3], wb[3];
  // the constants of a wrist at joint 4 not in ZYZ form (general_wrist_lanes), ok when its
  // axes are revolute and h_5 is parallel to neither h_4 nor h_6
  struct GeneralWrist {
    bool ok;
    double C0, rho, inv_rho, e1, e2, phi, cphi, sphi;
    double P[3][2], K[3][2][3];
  } gw;
  // the plane across axis 2 seen from joint 1 (AcrossAxis2; for chains of 3 axes or more)
  AcrossAxis2 ax2;
  Vec c0;                       // the wrist centre: axes 4 and 5 meeting (mark_wrists)
  // revolute axes 2 and 3 exactly parallel, h_3 = sigma23 h_2: R_2 R_3 is one rotation about
  // h_2 (wrist_matrix)
  bool parallel23;
  double sigma23;
  // how far past +-1 a cosine of reach may be (cosine()): EPS for the robot's own axes,
  // POLISH_REACH for an ideal arm's (plan.hpp)
  double reach;
  // the constants of the chain's family alone, a struct of the family's own file (its
  // prepare function makes it: own_new<T>(), its kernel reads it: own<T>())
  alignas(16) unsigned char family_data[512];
  template <class T> T& own_new() {
    static_assert(sizeof(T) <= sizeof(family_data) && std::is_trivially_destructible<T>::value,
                  "a family's constants fit Chain::family_data");
    return *new (family_data) T;
  }
  template <class T> const T& own() const {
    return *std::launder(reinterpret_cast<const T*>(family_data));
  }
};

inline void prepare_general_wrist(Chain& C);
inline Vec meeting_point(const Vec& r1, const Vec& h1, const Vec& r2, const Vec& h2);

// The chain's axes at the configuration where joint `free` (if >= 0) has the value v and every
// other joint is 0, without joint `free`: the product of exponentials can start from any
// configuration, so this is the chain of the other joints with joint `free` held at v. Its
// family's constants are prepared apart (families.hpp: FamilyRow::prepare, prepare_plan).
inline void chain_of(const Model& model, Chain& C, long free = -1, double v = 0.0) {
  long m = model.frames();
  double frames[16 * (MAX_AXES + 2)], q[MAX_AXES] = {0.0};   // model.n <= MAX_AXES
  if (free >= 0) q[free] = v;
  fk_into(q, model, frames);
  C.n = 0;
  for (long i = 0; i < model.n; ++i) {
    if (i == free) continue;
    const double* F = frames + 16 * (model.modified ? i + 1 : i);   // z_{i-1} or z_i
    C.h[C.n] = {F[2], F[6], F[10]};
    C.r[C.n] = {F[3], F[7], F[11]};
    C.prismatic[C.n] = model.prismatic(i);
    ++C.n;
  }
  std::copy(frames + 16 * (m - 1), frames + 16 * m, C.M);
  C.reach = EPS;
}

// The wrist at joint 4 and the rotations before it: C.zyz, C.sigma, C.parallel23, the
// wrist's bases and centre c0 (axes 4 and 5 meeting), and its general form's constants.
inline void mark_wrists(Chain& C) {
  for (long w = 0; w < C.n; ++w) {
    C.zyz[w] = false;
    if (w + 2 >= C.n || C.prismatic[w] || C.prismatic[w + 1] || C.prismatic[w + 2]) continue;
    const Vec &a = C.h[w], &b = C.h[w + 1], &c = C.h[w + 2];
    C.zyz[w] = std::fabs(dot(a, b)) < ROUND_OFF && std::fabs(dot(b, c)) < ROUND_OFF &&
               norm(cross(a, c)) < ROUND_OFF;
    C.sigma[w] = dot(a, c) > 0.0 ? 1.0 : -1.0;
  }
  C.parallel23 = false;
  if (C.n >= 3 && !C.prismatic[1] && !C.prismatic[2]) {
    for (double sg : {1.0, -1.0})
      if (C.h[2][0] == sg * C.h[1][0] && C.h[2][1] == sg * C.h[1][1] &&
          C.h[2][2] == sg * C.h[1][2]) {
        C.parallel23 = true;
        C.sigma23 = sg;
      }
  }
  C.gw.ok = false;
  if (C.n >= 5) {
    const Vec &z = C.h[3], &y = C.h[4];
    C.wb[0] = cross(y, z);
    C.wb[1] = y;
    C.wb[2] = z;
    for (int j = 0; j < 3; ++j) C.wl[j] = C.wb[j];
    if (C.n >= 6 && !C.zyz[3]) prepare_general_wrist(C);
  }
  if (C.n >= 6) C.c0 = meeting_point(C.r[3], C.h[3], C.r[4], C.h[4]);   // NaN where 4 || 5
}

// C.gw, C.wl and C.wb for the wrist at joint 4 when it is not in ZYZ form: h_a . rot(h_b,
// q_b) h_c = C0 + A cos q_b + B sin q_b = C0 + rho cos(q_b - phi), and the parts P_k, T_k
// of rot(h_b, q_b) h_c = P_0 + c P_1 + s P_2 (in B_l) and rot(h_b, -q_b) h_a = T_0 + c T_1
// - s T_2 (in B_r), their x and y components.
inline void prepare_general_wrist(Chain& C) {
  const Vec &ha = C.h[3], &hb = C.h[4], &hc = C.h[5];
  Vec ya = perp(hb, ha), yc = perp(hb, hc);
  if (C.prismatic[3] || C.prismatic[4] || C.prismatic[5] || norm(ya) < EPS ||
      norm(yc) < EPS)
    return;
  ya = (1.0 / norm(ya)) * ya;
  yc = (1.0 / norm(yc)) * yc;
  C.wl[0] = cross(ya, ha);
  C.wl[1] = ya;
  C.wl[2] = ha;
  C.wb[0] = cross(yc, hc);
  C.wb[1] = yc;
  C.wb[2] = hc;
  Chain::GeneralWrist& g = C.gw;
  double kbc = dot(hb, hc), kab = dot(ha, hb);
  Vec bc = cross(hb, hc), ba = cross(hb, ha);   // (ba only for the angle t_ab)
  // h_a . rot(h_b, q_b) h_c spans [cos(t_ab + t_bc), cos(t_ab - t_bc)] (t: the angles
  // between the axes), so that C0 = cos t_ab cos t_bc, rho = sin t_ab sin t_bc, and the
  // margins e1 = C0 + rho - 1, e2 = rho - C0 - 1 that decide the roots near the wrist's
  // singular directions come from the half angles, not from differences of numbers near 1
  double t_ab = std::atan2(norm(ba), kab), t_bc = std::atan2(norm(bc), kbc);
  double h1 = std::sin(0.5 * (t_ab - t_bc)), h2 = std::cos(0.5 * (t_ab + t_bc));
  g.C0 = kab * kbc;
  g.rho = std::sin(t_ab) * std::sin(t_bc);
  g.inv_rho = 1.0 / g.rho;
  g.e1 = -2.0 * h1 * h1;
  g.e2 = -2.0 * h2 * h2;
  double A = dot(ha, hc) - g.C0, B = dot(ha, bc);
  g.phi = std::atan2(B, A);
  g.cphi = std::cos(g.phi);
  g.sphi = std::sin(g.phi);
  Vec P[3] = {kbc * hb, hc - kbc * hb, bc};
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 2; ++i) g.P[k][i] = dot(C.wl[i], P[k]);
  // rot(h_b, -q_b) = h_b h_b^T + c (I - h_b h_b^T) - s [h_b]x (eq. 2.46), from B_l to B_r's
  // x and y: K_k[i][j] = r_i . (term k) l_j
  for (int j = 0; j < 3; ++j) {
    const Vec& l = C.wl[j];
    Vec t[3] = {dot(hb, l) * hb, l - dot(hb, l) * hb, cross(hb, l)};
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 2; ++i) g.K[k][i][j] = dot(C.wb[i], t[k]);
  }
  g.ok = true;
}

// The plane across axis 2 seen from joint 1 (Chain::ax2), for chains of 3 axes or more.
inline void prepare_across_axis2(Chain& C) {
  if (C.n < 3) return;
  AcrossAxis2& P = C.ax2;
  const Vec &h1 = C.h[0], &h2 = C.h[1];
  P.e[0] = across(h2);
  P.e[1] = cross(h2, P.e[0]);
  for (int i = 0; i < 2; ++i) {
    P.k[i] = dot(h1, P.e[i]);
    P.P[i] = perp(P.e[i], h1);
    P.B[i] = cross(h1, P.e[i]);
    P.o[i] = dot(P.e[i], C.r[0] - C.r[1]);
  }
}


// The point x moved by joint i at value q.
inline Vec move(const Chain& C, long i, double q, const Vec& x) {
  return C.prismatic[i] ? x + q * C.h[i] : C.r[i] + rotate(C.h[i], q, x - C.r[i]);
}

// The closest point of line (r1, h1) to line (r2, h2), midway between them (not parallel).
inline Vec meeting_point(const Vec& r1, const Vec& h1, const Vec& r2, const Vec& h2) {
  Vec w = r1 - r2;
  double b = dot(h1, h2), d = dot(h1, w), e = dot(h2, w), den = 1.0 - b * b;
  double s = (b * e - d) / den, t = (e - b * d) / den;
  return 0.5 * ((r1 + s * h1) + (r2 + t * h2));
}

// -- the target --------------------------------------------------------------------------------

// G = T_target M^-1, the motion the joints must produce: G x = R x + p (per lane).
template <class V> struct MotionOf {
  RotOf<V> R;
  Vec3<V> p;
  template <class B> DHK_INLINE auto operator()(const Vec3<B>& x) const { return R * x + p; }
};

// The lanes' motions of the end frames T[0 .. lanes - 1] (4 x 4 each).
template <class V> DHK_INLINE MotionOf<V> motion_of_lanes(const Chain& C, const double* const T[]) {
  MotionOf<V> G;
  const double* M = C.M;
  V Te[12];
  for (int e = 0; e < 12; ++e) Te[e] = element<V>(T, e);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      G.R.m[3 * r + c] = Te[4 * r] * M[4 * c] + Te[4 * r + 1] * M[4 * c + 1]
                         + Te[4 * r + 2] * M[4 * c + 2];
  Vec pM = {M[3], M[7], M[11]};
  Vec3<V> pT = {Te[3], Te[7], Te[11]};
  G.p = pT - G.R * pM;
  return G;
}

using Motion = MotionOf<double>;

inline Motion motion_of(const Chain& C, const double* T) {
  const double* ends[1] = {T};
  return motion_of_lanes<double>(C, ends);
}

// The point on the line (r, h) level with x along h.
template <class X> DHK_INLINE Vec3<X> level(const Vec& r, const Vec& h, const Vec3<X>& x) {
  return r + dot(h, x - r) * h;
}

// The chain read from the end: joints n..1 on the same axes, and the motion G^-1 (with
// M = I), since G^-1 = g_n(-q_n) ... g_1(-q_1). A family of the reversed chain solves arms
// whose first joints have the structure (first three axes meeting at a point); its angles
// are the original ones negated, in reverse order. (Its family's constants: prepared apart.)
inline void reversed_chain(const Chain& C, Chain& R) {
  R.n = C.n;
  R.reach = C.reach;
  for (long i = 0; i < C.n; ++i) {
    R.h[i] = C.h[C.n - 1 - i];
    R.r[i] = C.r[C.n - 1 - i];
    R.prismatic[i] = C.prismatic[C.n - 1 - i];
  }
  for (int k = 0; k < 16; ++k) R.M[k] = (k % 5 == 0) ? 1.0 : 0.0;
}

template <class V> DHK_INLINE MotionOf<V> reversed_motion(const MotionOf<V>& G) {
  MotionOf<V> Gr;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Gr.R.m[3 * r + c] = G.R.m[3 * c + r];
  Gr.p = -1.0 * (Gr.R * G.p);
  return Gr;
}

// Joint values q (n) of a chain as those of the chain read from the end, into out, and
// back: in reverse order, negated.
inline void joints_from_the_end(const double* q, long n, double* out) {
  for (long i = 0; i < n; ++i) out[i] = -q[n - 1 - i];
}

// The k rows (of n) of a kernel on the chain read from the end as the chain's joint values
// (joints_from_the_end, in place).
inline void reverse_rows(double* Q, long k, long n) {
  for (long row = 0; row < k; ++row) {
    double* x = Q + row * n;
    std::reverse(x, x + n);
    for (long i = 0; i < n; ++i) x[i] = -x[i];
  }
}

}  // namespace dhk
