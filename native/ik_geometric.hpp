// Closed-form IK from the joint axes' geometry: the chain as axes and points at q = 0 (the
// product-of-exponentials form of the FK of eq. 3.3) and the Paden-Kahan subproblems.
//
// Independent of how the table is written (standard or modified DH, signs of alpha, theta
// and d offsets, base and tool transforms): only where the axes are matters. The families
// (which axes intersect or are parallel) are recognised in dh_kinematics.ik.families; a
// kernel here assumes its family's structure and returns raw candidates, which
// ik_analytic.hpp's solutions() checks with FK like every closed form.
#pragma once

#include <array>
#include <utility>

#include "ik_numeric.hpp"
#include "tolerances.hpp"

namespace dhk {

using Vec = std::array<double, 3>;
inline Vec operator+(const Vec& a, const Vec& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline Vec operator-(const Vec& a, const Vec& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Vec operator*(double s, const Vec& a) { return {s * a[0], s * a[1], s * a[2]}; }
inline double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec& a) { return std::sqrt(dot(a, a)); }
inline Vec perp(const Vec& a, const Vec& k) { return a - dot(a, k) * k; }   // across unit k

// An angle by its cosine and sine, so that a rotation by an angle just solved for (from the
// atan2 arguments) or used several times costs no further trigonometric call.
struct CS {
  double c, s;
  CS operator-() const { return {c, -s}; }
};
inline CS cs_of(double t) { return {std::cos(t), std::sin(t)}; }

// Rodrigues (eq. 2.46): p rotated by the angle (c, s) about the unit axis k through the origin.
inline Vec rotate(const Vec& k, CS a, const Vec& p) {
  return a.c * p + a.s * cross(k, p) + ((1.0 - a.c) * dot(k, p)) * k;
}
inline Vec rotate(const Vec& k, double t, const Vec& p) { return rotate(k, cs_of(t), p); }

// 3 x 3 row-major rotations
struct Rot {
  double m[9];
  Vec operator*(const Vec& v) const {
    return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
            m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
  }
  Vec t(const Vec& v) const {          // R^T v
    return {m[0] * v[0] + m[3] * v[1] + m[6] * v[2], m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
            m[2] * v[0] + m[5] * v[1] + m[8] * v[2]};
  }
};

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
  // zyz_matrix's wrist bases at joint 4, wl = B_l and wb = B_r of L = B_l^T W B_r. For a ZYZ
  // wrist both are (h_5 x h_4, h_5, h_4); for another (GeneralWrist) B_l = (x_4, y_4, h_4)
  // and B_r = (x_6, y_6, h_6), y_i the unit h_5 across h_i and x_i = y_i x h_i.
  Vec wl[3], wb[3];
  // the constants of a wrist at joint 4 not in ZYZ form (general_wrist_defer), ok when its
  // axes are revolute and h_5 is parallel to neither h_4 nor h_6
  struct GeneralWrist {
    bool ok;
    double C0, rho, inv_rho, e1, e2, phi, cphi, sphi;
    double P[3][2], K[3][2][3];
  } gw;
  // wrist_2_3_parallel's parts that depend on the chain alone (prepare_wrist_2_3): c0 (axes 4
  // and 5 meeting), p3 = c0 - r_3 with h_3 x p3, h_3 . p3, its part across h_3 (pp3, its
  // length, h_3 x pp3), and SP4's h_2 across h_1, h_1 x h_2, h_1 . h_2, h_2 . (c0 - r_1)
  Vec c0, p3, h3_p3, pp3, h3_pp3, h2_across1, h1_h2;
  double d3, np3, k12, d4;
  // wrist_1_2_intersecting's: s12 (axes 1 and 2 meeting), and of its SP3 (|g_3 c0 - s12| =
  // d) the parts that do not depend on d: c = (sp3_sum - d^2) / sp3_den, atan2 (y, x)
  Vec s12;
  double sp3_sum, sp3_den, sp3_y, sp3_x;
  // revolute axes 2 and 3 exactly parallel, h_3 = sigma23 h_2: R_2 R_3 is one rotation about
  // h_2 (zyz_matrix)
  bool parallel23;
  double sigma23;
  // how far past +-1 a cosine of reach may be (cosine()): EPS for the robot's own axes,
  // POLISH_REACH for an ideal arm's (plan.hpp)
  double reach;
};

inline void mark_wrists(Chain& C);
inline void prepare_general_wrist(Chain& C);
inline void prepare_wrist_2_3(Chain& C);
inline Vec meeting_point(const Vec& r1, const Vec& h1, const Vec& r2, const Vec& h2);

// The chain's axes at the configuration where joint `free` (if >= 0) has the value v and every
// other joint is 0, without joint `free`: the product of exponentials can start from any
// configuration, so this is the chain of the other joints with joint `free` held at v.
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
  mark_wrists(C);
  prepare_wrist_2_3(C);
}

// C.zyz and C.sigma from its axes.
inline void mark_wrists(Chain& C) {
  for (long w = 0; w < C.n; ++w) {
    C.zyz[w] = false;
    if (w + 2 >= C.n || C.prismatic[w] || C.prismatic[w + 1] || C.prismatic[w + 2]) continue;
    const Vec &a = C.h[w], &b = C.h[w + 1], &c = C.h[w + 2];
    C.zyz[w] = std::fabs(dot(a, b)) < 1e-12 && std::fabs(dot(b, c)) < 1e-12 &&
               norm(cross(a, c)) < 1e-12;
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
}

// C.gw, C.wl and C.wb for the wrist at joint 4 when it is not in ZYZ form: h_a . rot(h_b,
// q_b) h_c = C0 + A cos q_b + B sin q_b = C0 + rho cos(q_b - phi), and the parts P_k, T_k
// of rot(h_b, q_b) h_c = P_0 + c P_1 + s P_2 (in B_l) and rot(h_b, -q_b) h_a = T_0 + c T_1
// - s T_2 (in B_r), their x and y components.
inline void prepare_general_wrist(Chain& C) {
  const Vec &ha = C.h[3], &hb = C.h[4], &hc = C.h[5];
  Vec ya = perp(hb, ha), yc = perp(hb, hc);
  if (C.prismatic[3] || C.prismatic[4] || C.prismatic[5] || norm(ya) < 1e-9 ||
      norm(yc) < 1e-9)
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

// The chain's parts wrist_2_3_parallel reads (Chain: c0 ... d4), for chains of 6 axes.
inline void prepare_wrist_2_3(Chain& C) {
  if (C.n >= 6) {
    C.c0 = meeting_point(C.r[3], C.h[3], C.r[4], C.h[4]);    // NaN where 4 || 5: unused
    const Vec& h3 = C.h[2];
    C.p3 = C.c0 - C.r[2];
    C.h3_p3 = cross(h3, C.p3);
    C.d3 = dot(h3, C.p3);
    C.pp3 = perp(C.p3, h3);
    C.np3 = norm(C.pp3);
    C.h3_pp3 = cross(h3, C.pp3);
    C.h2_across1 = perp(C.h[1], C.h[0]);
    C.h1_h2 = cross(C.h[0], C.h[1]);
    C.k12 = dot(C.h[0], C.h[1]);
    C.d4 = dot(C.h[1], C.c0 - C.r[0]);
    C.s12 = meeting_point(C.r[0], C.h[0], C.r[1], C.h[1]);  // NaN where 1 || 2: unused
    Vec p = C.c0 - C.r[2], q = C.s12 - C.r[2], pp = perp(p, h3), qp = perp(q, h3);
    double np = norm(pp), nq = norm(qp), dk = dot(h3, p - q);
    C.sp3_sum = np * np + nq * nq + dk * dk;
    C.sp3_den = np < 1e-12 || nq < 1e-12 ? 0.0 : 2.0 * np * nq;   // 0: no solution
    C.sp3_y = dot(h3, cross(pp, qp));
    C.sp3_x = dot(pp, qp);
  }
}

// chain_of's chain, kept per thread for the last model (and held joint) it was built for:
// a robot's calls reuse it, the key being the packed table's contents. With `reversed`, the
// chain read from the end (reversed_chain), made once when first asked for.
inline void reversed_chain(const Chain& C, Chain& R);
inline const Chain& cached_chain(const Model& model, long free = -1, double v = 0.0,
                                 bool reversed = false) {
  struct Entry {
    double key[ROW_SIZE * MAX_AXES + PACK_EXTRA];
    long size = -1, free = -2;
    double v = 0.0;
    Chain C, R;
    bool has_r = false;
  };
  thread_local Entry e;
  long size = pack_size(model.n);
  bool hit = size == e.size && free == e.free && (free < 0 || v == e.v) &&
             std::memcmp(e.key, model.params, sizeof(double) * size) == 0;
  if (!hit) {
    chain_of(model, e.C, free, v);
    std::copy(model.params, model.params + size, e.key);
    e.size = size;
    e.free = free;
    e.v = v;
    e.has_r = false;
  }
  if (!reversed) return e.C;
  if (!e.has_r) {
    reversed_chain(e.C, e.R);
    e.has_r = true;
  }
  return e.R;
}

// The point x moved by joint i at value q, and the direction v turned by it.
inline Vec move(const Chain& C, long i, double q, const Vec& x) {
  return C.prismatic[i] ? x + q * C.h[i] : C.r[i] + rotate(C.h[i], q, x - C.r[i]);
}
inline Vec turn(const Chain& C, long i, double q, const Vec& v) {
  return C.prismatic[i] ? v : rotate(C.h[i], q, v);
}

// The closest point of line (r1, h1) to line (r2, h2), midway between them (not parallel).
inline Vec meeting_point(const Vec& r1, const Vec& h1, const Vec& r2, const Vec& h2) {
  Vec w = r1 - r2;
  double b = dot(h1, h2), d = dot(h1, w), e = dot(h2, w), den = 1.0 - b * b;
  double s = (b * e - d) / den, t = (e - b * d) / den;
  return 0.5 * ((r1 + s * h1) + (r2 + t * h2));
}

// -- Paden-Kahan subproblems (axes are unit vectors through the origin) -----------------------

// Deferred atan2: a kernel queues each angle's atan2 arguments, solves the whole queue in one
// trig::atan2_n, then reads its angles as offset + si ang_i + sj ang_j (phi +- acos c, a + pi,
// ...: the same roundings as adding the angles at once). Its cosines and sines come from the
// same sides, so no angle is needed before the end.
constexpr long MAX_DEFERRED = 48;
struct Atan2Queue {
  double Y[MAX_DEFERRED], X[MAX_DEFERRED], ang[MAX_DEFERRED];
  long m = 0;
  long add(double y, double x) {
    Y[m] = y;
    X[m] = x;
    return m++;
  }
  void run() {                          // padded to whole blocks of four
    long w = (m + 3) / 4 * 4;
    for (long i = m; i < w; ++i) Y[i] = X[i] = 1.0;
    trig::atan2_n(Y, X, ang, w);
  }
};

// (no member initializers: tables of them are built per target and filled as solved)
struct Lazy {
  long i, j;                           // queue slots, or -1
  double si, sj, offset;
  double of(const Atan2Queue& A) const {       // (offset 0: + 0.0 changes no bit but -0.0's)
    double v = offset + si * (i >= 0 ? A.ang[i] : 0.0);
    return j >= 0 ? v + sj * A.ang[j] : v;
  }
};
inline Lazy lazy(long i, long j = -1, double si = 1.0, double sj = 1.0, double offset = 0.0) {
  return Lazy{i, j, si, sj, offset};
}
inline Lazy known(double v) { return lazy(-1, -1, 1.0, 1.0, v); }

// SP1: the angle turning p about k onto q (their components along k ignored); `fallback`
// when either has none across k (the angle is free there: a singular configuration); also
// its cosine and sine (from the atan2 arguments).
// (sp1_across: from p and q's parts across k, pp and qp)
inline Lazy sp1_across(const Vec& pp, const Vec& qp, const Vec& k, double fallback,
                       Atan2Queue& A, CS& cs) {
  if (dot(pp, pp) < 1e-24 || dot(qp, qp) < 1e-24) {
    cs = cs_of(fallback);
    return known(fallback);
  }
  double y = dot(k, cross(pp, qp)), x = dot(pp, qp), inv = 1.0 / std::sqrt(x * x + y * y);
  cs = {x * inv, y * inv};
  return lazy(A.add(y, x));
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

// Clamp a cosine that rounding pushed just past +-1; false if it is really out of range.
// With an ideal arm's `slack` (Chain::reach, plan.hpp), a cosine within it of +-1 is moved to
// +-(1 - slack): the ideal arm's fold (an elbow straight, a wrist centre at the edge of reach)
// is not the real arm's, and a start on each side of it lets Newton find the real arm's two
// solutions there, or neither where it does not reach.
inline bool cosine(double& c, double slack = EPS) {
  if (c > 1.0 + slack || c < -1.0 - slack || !std::isfinite(c)) return false;
  if (slack > EPS) {
    if (std::fabs(c) > 1.0 - slack) c = std::copysign(1.0 - slack, c);
    return true;
  }
  c = std::min(1.0, std::max(-1.0, c));
  return true;
}

// Both angles phi +- acos(c) into t, phi = atan2(y, x), with their (cos, sin) (one when they
// coincide); returns their number. (pair_defer_r: with r = |(x, y)| known; pair_about: with
// phi known, its (cos, sin) cp, sp.)
inline int pair_about(Lazy phi, double cp, double sp, double c, Atan2Queue& A, Lazy t[2],
                      CS cs[2]) {
  double sa = std::sqrt((1 - c) * (1 + c));
  long a = A.add(sa, c);                              // acos c = atan2(sin, c)
  t[0] = lazy(phi.i, a, 1.0, 1.0, phi.offset);
  cs[0] = {cp * c - sp * sa, sp * c + cp * sa};
  if (c == 1.0) return 1;                             // acos c = 0
  t[1] = lazy(phi.i, a, 1.0, -1.0, phi.offset);
  cs[1] = {cp * c + sp * sa, sp * c - cp * sa};
  return 2;
}

inline int pair_defer_r(double y, double x, double r, double c, Atan2Queue& A, Lazy t[2],
                        CS cs[2]) {
  double inv = 1.0 / r, cp = r > 0 ? x * inv : 1.0, sp = r > 0 ? y * inv : 0.0;
  return pair_about(lazy(A.add(y, x)), cp, sp, c, A, t, cs);
}

inline int pair_defer(double y, double x, double c, Atan2Queue& A, Lazy t[2], CS cs[2]) {
  return pair_defer_r(y, x, std::sqrt(x * x + y * y), c, A, t, cs);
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

// SP2: (t1, t2) with rot(k1, t1) rot(k2, t2) p = q, k1 and k2 not parallel; 0-2 pairs. The
// middle vector c = rot(k2, t2) p = rot(k1, -t1) q has k1 . c = k1 . q, k2 . c = k2 . p and
// |c| = |p|: c = a k1 + b k2 + g (k1 x k2). t1 = fallback1 where c lies along k1. With an
// ideal arm's `slack` (cosine()'s), g^2 within slack |p|^2 / |k1 x k2|^2 of 0 gives a start on
// each side of the fold (g^2 = that bound).
inline int sp2_defer(const Vec& p, const Vec& q, const Vec& k1, const Vec& k2, double fallback1,
                     Atan2Queue& A, Lazy L1[2], Lazy L2[2], CS cs1[2], CS cs2[2],
                     double slack = EPS) {
  double k12 = dot(k1, k2), k1q = dot(k1, q), k2p = dot(k2, p), pp = dot(p, p);
  Vec n = cross(k1, k2);
  double nn = dot(n, n);
  if (nn < 1e-20) return 0;
  double inv = 1.0 / nn;
  double a = (k1q - k12 * k2p) * inv;
  double b = (k2p - k12 * k1q) * inv;
  double g2 = (pp - a * a - b * b - 2.0 * a * b * k12) * inv;
  if (slack > EPS) {
    double fold = slack * pp * inv;
    if (g2 < -fold) return 0;
    g2 = std::max(g2, fold);
  }
  if (g2 < -1e-9 * std::max(1.0, pp)) return 0;
  double g = std::sqrt(std::max(0.0, g2));
  int count = g > 0.0 ? 2 : 1;
  // the parts across the axes: of p (k_2) and q (k_1) once; c's from k_2 . c = k_2 . p and
  // k_1 . c = k_1 . q
  Vec p2 = p - k2p * k2, q1 = q - k1q * k1;
  for (int j = 0; j < count; ++j) {
    Vec c = a * k1 + b * k2 + (j == 0 ? g : -g) * n;
    L2[j] = sp1_across(p2, c - k2p * k2, k2, 0.0, A, cs2[j]);
    L1[j] = sp1_across(c - k1q * k1, q1, k1, fallback1, A, cs1[j]);
  }
  return count;
}

// SP3: t with |rot(k, t) p - q| = d; 0-2.
inline int sp3_defer(const Vec& p, const Vec& q, const Vec& k, double d, Atan2Queue& A,
                     Lazy t[2], CS cs[2], double slack = EPS) {
  Vec pp = perp(p, k), qp = perp(q, k);
  double np = norm(pp), nq = norm(qp), dk = dot(k, p - q);
  if (np < 1e-12 || nq < 1e-12) return 0;
  double c = (np * np + nq * nq + dk * dk - d * d) / (2.0 * np * nq);
  if (!cosine(c, slack)) return 0;
  return pair_defer(dot(k, cross(pp, qp)), dot(pp, qp), c, A, t, cs);
}

inline int sp3(const Vec& p, const Vec& q, const Vec& k, double d, double t[2]) {
  return pair_now([&](Atan2Queue& A, Lazy* L, CS* cs) { return sp3_defer(p, q, k, d, A, L, cs); },
                  t);
}

// SP4: t with h . rot(k, t) p = d; 0-2. rot(k, t) p = (k . p) k + cos t p_perp + sin t k x p.
inline int sp4_defer(const Vec& h, const Vec& p, const Vec& k, double d, Atan2Queue& A,
                     Lazy t[2], CS cs[2], double slack = EPS) {
  double A_ = dot(h, perp(p, k)), B = dot(h, cross(k, p));
  double R = trig::norm2(A_, B);
  if (R < 1e-12) return 0;
  double c = (d - dot(k, p) * dot(h, k)) / R;
  if (!cosine(c, slack)) return 0;
  return pair_defer(B, A_, c, A, t, cs);
}

// -- the target --------------------------------------------------------------------------------

// G = T_target M^-1, the motion the joints must produce: G x = R x + p.
struct Motion {
  Rot R;
  Vec p;
  Vec operator()(const Vec& x) const { return R * x + p; }
  // R b_j of the wrist basis at joint 4 (zyz_matrix), made once per target when first needed,
  // and R_1^T R b_j for the last theta_1 it was asked for (arm solutions come in pairs)
  mutable bool rb_ready = false, n_ready = false;
  mutable Vec RB[3], N[3];
  mutable CS n_cs;
};

inline Motion motion_of(const Chain& C, const double* T) {
  Motion G;
  const double* M = C.M;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      G.R.m[3 * r + c] = T[4 * r] * M[4 * c] + T[4 * r + 1] * M[4 * c + 1]
                         + T[4 * r + 2] * M[4 * c + 2];
  Vec pM = {M[3], M[7], M[11]}, pT = {T[3], T[7], T[11]};
  G.p = pT - G.R * pM;
  return G;
}

// The rotation the joints from `first` on must still produce, after joints 0..first-1 at q.
// cs: the cosines and sines of q[0..first) when the caller has them (else computed here).
// R_first^T..R_1^T v: v turned back through joints 1..first, whose angles' (cos, sin) are cs.
inline Vec turned_back(const Chain& C, const CS* cs, long first, Vec v) {
  for (long i = 0; i < first; ++i)
    if (!C.prismatic[i]) v = rotate(C.h[i], -cs[i], v);
  return v;
}


// A unit vector across the unit vector k.
inline Vec across(const Vec& k) {
  Vec e = std::fabs(k[0]) < 0.9 ? Vec{1.0, 0.0, 0.0} : Vec{0.0, 1.0, 0.0};
  Vec v = perp(e, k);
  return (1.0 / norm(v)) * v;
}

// The rows of a wrist with C.zyz[w]: in the basis x = h_b x h_a, y = h_b, z = h_a, the
// rotation W the wrist must produce is R_z(q_a) R_y(q_b) R_z(sigma q_c) = B^T W B = L
// (zyz_matrix), ZYZ Euler angles (Spong eq. 2.27-2.29) with the second solution (q_a + pi,
// -q_b, q_c + pi); at q_b = 0 or pi only the sum or difference of q_a and q_c is fixed and
// q_a = free_a. zyz_defer queues their atan2s (wrist4_defer picks it or the general wrist);
// emit_wrist appends the rows to Q.
struct ZyzRows {
  Lazy a[2], b[2], c[2];
  int m;
};


inline void zyz_defer(const double* L, double free_a, Atan2Queue& A, ZyzRows& z) {
  double sb2 = L[2] * L[2] + L[5] * L[5], sb = std::sqrt(sb2), cb = L[8];
  if (sb2 > 1e-24) {                                   // q_b away from 0 and pi
    // q_c from R_y(-q_b) R_z(-q_a) L e_1 = R_z(sigma q_c) e_1, not from L's row 3 alone: the
    // errors of q_a and q_c near q_b = 0 then cancel in the pose
    double inv = 1.0 / sb, ca = L[2] * inv, sa = L[5] * inv, x = ca * L[0] + sa * L[3];
    long a = A.add(L[5], L[2]), b = A.add(sb, cb), c = A.add(ca * L[3] - sa * L[0],
                                                                cb * x - sb * L[6]);
    z.a[0] = lazy(a);
    z.b[0] = lazy(b);
    z.c[0] = lazy(c);
    z.a[1] = lazy(a, -1, 1.0, 1.0, M_PI);
    z.b[1] = lazy(b, -1, -1.0);
    z.c[1] = lazy(c, -1, 1.0, 1.0, M_PI);
    z.m = 2;
  } else if (cb > 0.0) {                               // R_z(q_a + sigma q_c)
    z.a[0] = known(free_a);
    z.b[0] = known(0.0);
    z.c[0] = lazy(A.add(L[3], L[0]), -1, 1.0, 1.0, -free_a);
    z.m = 1;
  } else {                                             // R_z(q_a - sigma q_c) R_y(pi)
    z.a[0] = known(free_a);
    z.b[0] = known(M_PI);
    z.c[0] = lazy(A.add(-L[3], -L[0]), -1, -1.0, 1.0, free_a);
    z.m = 1;
  }
}

// A wrist at joint 4 not in ZYZ form (C.gw.ok), from zyz_matrix's L = B_l^T W B_r, columns
// u = B_l^T W h_c and x = B_l^T W x_c. rot(h_a, q_a) rot(h_b, q_b) rot(h_c, q_c) = W gives
// h_a . rot(h_b, q_b) h_c = u_z: q_b = phi +- beta, cos beta = (u_z - C0) / rho (SP4), its
// sine from 1 -+ u_z = |u_xy|^2 / (1 +- u_z) so that it keeps its digits near the singular
// directions; rot(h_a, q_a) turns rot(h_b, q_b) h_c onto W h_c (SP1 in B_l; q_a = free_a
// where either lies along h_a), and rot(h_c, q_c) x_c = R_b^T R_a^T W x_c (in B_r: K), so
// that q_c takes up q_a's error near the singularity.
inline void general_wrist_defer(const Chain& C, const double* L, double free_a, Atan2Queue& A,
                                ZyzRows& z) {
  const Chain::GeneralWrist& g = C.gw;
  double ux = L[2], uy = L[5], uz = L[8], su2 = ux * ux + uy * uy;
  bool up = uz > 0.0;
  double big = up ? 1.0 + uz : 1.0 - uz, small = su2 / big;    // 1 +- u_z and 1 -+ u_z
  double f1 = g.e1 + (up ? small : big), f2 = g.e2 + (up ? big : small), tol = 1e-9 * g.rho;
  z.m = 0;
  if (f1 < -tol || f2 < -tol) return;                   // out of the wrist's reach
  double sb = std::sqrt(std::max(0.0, f1) * std::max(0.0, f2)), cb = uz - g.C0;
  double sbeta = sb * g.inv_rho, cbeta = cb * g.inv_rho;
  long b = A.add(sb, cb);
  z.m = sb > 0.0 ? 2 : 1;
  for (int j = 0; j < z.m; ++j) {
    double sg = j == 0 ? 1.0 : -1.0;                    // q_b = phi + sg beta
    double c = g.cphi * cbeta - sg * g.sphi * sbeta, s = g.sphi * cbeta + sg * g.cphi * sbeta;
    double px = g.P[0][0] + c * g.P[1][0] + s * g.P[2][0];
    double py = g.P[0][1] + c * g.P[1][1] + s * g.P[2][1];
    // (x, y) = r (cos q_a, sin q_a): w = r R_a^T (W x_c in B_l), whose direction q_c reads
    double y = px * uy - py * ux, x = px * ux + py * uy, r;
    if (su2 < 1e-24 || px * px + py * py < 1e-24) {
      z.a[j] = known(free_a);
      CS a = cs_of(free_a);
      x = a.c;
      y = a.s;
      r = 1.0;
    } else {
      z.a[j] = lazy(A.add(y, x));
      r = std::sqrt(x * x + y * y);
    }
    z.b[j] = lazy(b, -1, sg, 1.0, g.phi);
    double w[3] = {x * L[0] + y * L[3], x * L[3] - y * L[0], r * L[6]};
    double t[2];
    for (int i = 0; i < 2; ++i) {
      const double *k0 = g.K[0][i], *k1 = g.K[1][i], *k2 = g.K[2][i];
      t[i] = (k0[0] * w[0] + k0[1] * w[1] + k0[2] * w[2]) +
             c * (k1[0] * w[0] + k1[1] * w[1] + k1[2] * w[2]) -
             s * (k2[0] * w[0] + k2[1] * w[1] + k2[2] * w[2]);
    }
    z.c[j] = lazy(A.add(t[1], t[0]));
  }
}

// Rows k.. of Q: copies of row `base` with wrist w's deferred angles (joint w + 2's times
// sigma); k advances past them.
inline int emit_wrist(long w, const ZyzRows& z, double sigma, const Atan2Queue& A, double* Q,
                      long n, long base, long& k) {
  for (int j = 0; j < z.m && k < MAX_SOLUTIONS; ++j) {
    double* row = Q + n * k;
    if (row != Q + n * base) copy_row(Q + n * base, n, row);
    row[w] = z.a[j].of(A);
    row[w + 1] = z.b[j].of(A);
    row[w + 2] = sigma * z.c[j].of(A);
    ++k;
  }
  return z.m;
}

// The wrist at joint 4 (axes 4, 5, 6 through one point) from zyz_matrix's L: ZYZ angles, or
// the general form (no rows where axis 5 is parallel to axis 4 or 6: not a wrist). Its rows'
// joint 6 is sigma times the queued angle (emit_wrist).
inline double wrist4_defer(const Chain& C, const double* L, double free_a, Atan2Queue& A,
                           ZyzRows& z) {
  if (C.zyz[3]) {
    zyz_defer(L, free_a, A, z);
    return C.sigma[3];
  }
  z.m = 0;
  if (C.gw.ok) general_wrist_defer(C, L, free_a, A, z);
  return 1.0;
}

// The point on the line (r, h) level with x along h.
inline Vec level(const Vec& r, const Vec& h, const Vec& x) { return r + dot(h, x - r) * h; }

// The chain read from the end: joints n..1 on the same axes, and the motion G^-1 (with
// M = I), since G^-1 = g_n(-q_n) ... g_1(-q_1). A family of the reversed chain solves arms
// whose first joints have the structure (first three axes meeting at a point); its angles
// are the original ones negated, in reverse order.
inline void reversed_chain(const Chain& C, Chain& R) {
  R.n = C.n;
  R.reach = C.reach;
  for (long i = 0; i < C.n; ++i) {
    R.h[i] = C.h[C.n - 1 - i];
    R.r[i] = C.r[C.n - 1 - i];
    R.prismatic[i] = C.prismatic[C.n - 1 - i];
  }
  mark_wrists(R);
  prepare_wrist_2_3(R);
  for (int k = 0; k < 16; ++k) R.M[k] = (k % 5 == 0) ? 1.0 : 0.0;
}

inline Motion reversed_motion(const Motion& G) {
  Motion Gr;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Gr.R.m[3 * r + c] = G.R.m[3 * c + r];
  Gr.p = -1.0 * (Gr.R * G.p);
  return Gr;
}

// -- families ---------------------------------------------------------------------------------

// zyz_matrix's L = B_l^T W B_r for the wrist at joint 4 without forming W = R_3^T R_2^T
// R_1^T R_G: entry (i, j) is l_i . (R_3^T R_2^T N_j) with N_j = R_1^T R_G b_j (R_G b_j made
// once per target, N_j once per theta_1; the joints' cosines and sines in cs), R_2 R_3 being
// one rotation about h_2 by q_2 + sigma q_3 where the axes are exactly parallel. Only its
// columns 1 and 3, which the wrists read, are formed; the others are NaN.
inline void zyz_matrix(const Chain& C, const Motion& G, const CS* cs, double* L) {
  if (!G.rb_ready) {
    for (int j = 0; j < 3; ++j) G.RB[j] = G.R * C.wb[j];
    G.rb_ready = true;
  }
  if (!G.n_ready || G.n_cs.c != cs[0].c || G.n_cs.s != cs[0].s) {
    for (int j = 0; j < 3; ++j) G.N[j] = turned_back(C, cs, 1, G.RB[j]);
    G.n_cs = cs[0];
    G.n_ready = true;
  }
  const Vec *l = C.wl, *N = G.N;
  CS a{};                                        // q_2 + sigma q_3, where exactly parallel
  if (C.parallel23)
    a = {cs[1].c * cs[2].c - C.sigma23 * cs[1].s * cs[2].s,
         cs[1].s * cs[2].c + C.sigma23 * cs[1].c * cs[2].s};
  auto back23 = [&](Vec v) {                     // R_3^T R_2^T v
    if (C.parallel23) return rotate(C.h[1], -a, v);
    if (!C.prismatic[1]) v = rotate(C.h[1], -cs[1], v);
    return C.prismatic[2] ? v : rotate(C.h[2], -cs[2], v);
  };
  for (int j : {0, 2}) {
    Vec V = back23(N[j]);
    for (int i = 0; i < 3; ++i) L[3 * i + j] = dot(l[i], V);
  }
  L[1] = L[4] = L[7] = NAN;
}

// Row k of Q: the seed with the arm's joints q1, q2, q3 (the first of its wrist's rows).
inline double* arm_row(const double* seed, double q1, double q2, double q3, double* Q, long n,
                       long k) {
  double* row = Q + n * k;
  copy_row(seed, n, row);
  row[0] = q1;
  row[1] = q2;
  row[2] = q3;
  return row;
}

inline void arm_then_wrist(const Chain& C, const Motion& G, const double* seed, double q1,
                           double q2, double q3, double* Q, long& k, const CS* cs = nullptr) {
  long n = C.n, base = k;
  double* row = arm_row(seed, q1, q2, q3, Q, n, k);
  CS own[3];
  if (!cs) {
    for (int a = 0; a < 3; ++a) own[a] = cs_of(row[a]);
    cs = own;
  }
  double L[9];
  zyz_matrix(C, G, cs, L);
  Atan2Queue A;
  ZyzRows z;
  double sigma = wrist4_defer(C, L, seed[3], A, z);
  A.run();
  emit_wrist(3, z, sigma, A, Q, n, base, k);
}

// Up to four arm solutions (q_1..q_3 deferred) and their wrists at joint 4, whose atan2s go
// in the caller's queue: the kernels of a positioning arm and a spherical wrist.
struct ArmsAndWrists {
  struct Arm {
    Lazy q[3];
    ZyzRows wrist;
    double sigma;
  } arms[4];
  long m = 0;
  // arm solution (q1, q2, q3), cs their (cos, sin); inlined (a call per arm costs 20 %)
  DHK_INLINE void add(const Chain& C, const Motion& G, Lazy q1, Lazy q2, Lazy q3, const CS* cs,
                      double free_a, Atan2Queue& A) {
    Arm& arm = arms[m++];
    arm.q[0] = q1;
    arm.q[1] = q2;
    arm.q[2] = q3;
    double L[9];
    zyz_matrix(C, G, cs, L);
    arm.sigma = wrist4_defer(C, L, free_a, A, arm.wrist);
  }
  // their rows into Q (after A.run()); returns their number
  long emit(const Atan2Queue& A, const double* seed, double* Q, long n) const {
    long k = 0;
    for (long j = 0; j < m && k < MAX_SOLUTIONS; ++j) {
      const Arm& arm = arms[j];
      arm_row(seed, arm.q[0].of(A), arm.q[1].of(A), arm.q[2].of(A), Q, n, k);
      emit_wrist(3, arm.wrist, arm.sigma, A, Q, n, k, k);
    }
    return k;
  }
};

// Axes 4, 5, 6 meet at c0 (spherical wrist) and axes 2 and 3 are parallel (axis 1 is not):
// PUMA, KUKA, ABB, Fanuc, Staubli... with any offsets. Rotations about axes parallel to h_2
// keep the h_2 component of a point, so h_2 . g_1^-1(c) = h_2 . c0 gives q_1 (SP4); the
// distance of g_3 c0 from axis 2 gives q_3 (SP3), then q_2 (SP1) and the wrist.
inline long wrist_2_3_parallel(const Chain& C, const Motion& G, const double* seed, double* Q) {
  const Vec &h1 = C.h[0], &h2 = C.h[1], &h3 = C.h[2], &r1 = C.r[0], &r2 = C.r[1];
  Vec t = G(C.c0) - r1;                                        // c_t - r_1
  double th1 = dot(h1, t);
  // every atan2 of the up to 4 arm solutions and their wrists, in one queue
  Atan2Queue A;
  Lazy t1[2], t3[2];
  CS c1[2], c3[2];
  int n1 = 0;
  {                                    // SP4 (h_2 . g_1^-1 c_t = h_2 . c0), the chain's parts kept
    double a = dot(t, C.h2_across1), b = dot(t, C.h1_h2), R = trig::norm2(a, b);
    double c = R < 1e-12 ? 2.0 : (C.d4 - C.k12 * th1) / R;
    if (cosine(c, C.reach)) n1 = pair_defer(b, a, c, A, t1, c1);
  }
  if (norm(t - th1 * h1) < 1e-9) {      // wrist centre on axis 1: q_1 is free
    t1[0] = known(seed[0]);
    c1[0] = cs_of(seed[0]);
    n1 = 1;
  }
  Vec h1_t = cross(h1, t);
  ArmsAndWrists arms;
  for (int a = 0; a < n1; ++a) {
    const CS& e = c1[a];                                       // u = g_1^-1 c_t (Rodrigues)
    Vec w = (r1 - r2) + (e.c * t - e.s * h1_t + ((1.0 - e.c) * th1) * h1);   // u - r_2
    double wh = dot(h2, w);
    Vec w_across = w - wh * h2;                                // of axis 2
    // SP3: |g_3 c0 - r_2u| = |u across axis 2|, r_2u = r_2 + wh h_2 (u's level on axis 2)
    Vec q3 = (r2 - C.r[2]) + wh * h2, q3_across = q3 - dot(h3, q3) * h3;
    double nq = norm(q3_across), dk = C.d3 - dot(h3, q3), dist = norm(w_across);
    int n3 = 0;
    if (C.np3 >= 1e-12 && nq >= 1e-12) {
      double c = (C.np3 * C.np3 + nq * nq + dk * dk - dist * dist) / (2.0 * C.np3 * nq);
      if (cosine(c, C.reach))
        n3 = pair_defer(dot(C.h3_pp3, q3_across), dot(C.pp3, q3_across), c, A, t3, c3);
    }
    for (int b = 0; b < n3; ++b) {
      const CS& f = c3[b];                                     // g_3 c0 - r_2 (Rodrigues)
      Vec x = (C.r[2] - r2) + (f.c * C.p3 + f.s * C.h3_p3 + ((1.0 - f.c) * C.d3) * h3);
      CS cs[3] = {c1[a], {}, f};
      Lazy q2 = sp1_defer(x, w, h2, seed[1], A, cs[1]);
      arms.add(C, G, t1[a], q2, t3[b], cs, seed[3], A);
    }
  }
  A.run();
  return arms.emit(A, seed, Q, C.n);
}

// Axes 4, 5, 6 meet at c0, any positioning arm (Pieper's condition; axis 1 not parallel to
// axis 2). Rotating about axis 1 keeps a point's height h_1 . (x - r_1) and its distance to
// r_1, so u = g_2 g_3 c0 must have those of c_t: two equations a_i c_2 + b_i s_2 = g_i
// (pieper_rows) whose coefficients are affine in (cos q_3, sin q_3). (c_2, s_2) being a unit
// vector leaves Pieper's equation in q_3 alone, of degree 2 in (cos q_3, sin q_3)
// (pieper_quadratic): a quartic in tan(q_3 / 2) (Craig, Introduction to Robotics, sec. 4.6),
// whose real roots are isolated between those of its derivatives (real_roots). q_2 then
// solves the 2 x 2 system, q_1 is SP1, and the wrist as above.
struct PieperRow {
  double a, b, g;
};

inline void pieper_rows(const Chain& C, const Vec& c0, const Vec& ct, CS q3, PieperRow& e1,
                        PieperRow& e2) {
  const Vec &h1 = C.h[0], &r1 = C.r[0], &h2 = C.h[1], &r2 = C.r[1];
  Vec v = (C.r[2] - r2) + rotate(C.h[2], q3, c0 - C.r[2]);    // w - r_2, w = g_3 c0
  Vec vpar = dot(v, h2) * h2, vperp = v - vpar, hv = cross(h2, v);
  Vec d = r2 - r1, t = ct - r1;
  // height: h1 . (d + R_2 v) = h1 . t
  e1 = {dot(h1, vperp), dot(h1, hv), dot(h1, t) - dot(h1, d) - dot(h1, vpar)};
  // distance: |v|^2 + |d|^2 + 2 d . R_2 v = |t|^2
  e2 = {2.0 * dot(d, vperp), 2.0 * dot(d, hv),
        dot(t, t) - dot(v, v) - dot(d, d) - 2.0 * dot(d, vpar)};
}

// Pieper's equation at q_3 = (c, s). In the plane across h_2, (e1.a, e1.b) and (e2.a, e2.b)
// are h_1's and 2 (r_2 - r_1)'s parts there (h1p, dp) in a basis turning with q_3, scaled by
// |v_perp|; the unit-vector condition x^2 + y^2 = det^2 of the 2 x 2 system then has the
// factor |v_perp|^2 |h1p|^2 / 4, and what is left is
//   F = |dp|^2 g_1^2 + |h1p|^2 g_2^2 / 4 - (dp . h1p) g_1 g_2 - ((h1p x dp) . h_2)^2 |v_perp|^2,
// g_1, g_2 (pieper_rows' g) affine in (c, s) and |v_perp|^2 of degree 2.
struct PieperConst {
  double hh, dd, dh, w2, h12, d2, dsq, h1d, h1t, tt;
};

inline PieperConst pieper_const(const Chain& C, const Vec& ct) {
  const Vec &h1 = C.h[0], &h2 = C.h[1];
  Vec d = C.r[1] - C.r[0], t = ct - C.r[0];
  Vec h1p = perp(h1, h2), dp = perp(d, h2);
  double w = dot(cross(h1p, dp), h2);
  return {0.25 * dot(h1p, h1p), dot(dp, dp), dot(dp, h1p), w * w, dot(h1, h2), dot(d, h2),
          dot(d, d), dot(h1, d), dot(h1, t), dot(t, t)};
}

inline double pieper_quadratic(const Chain& C, const PieperConst& K, const Vec& c0, CS q3) {
  const Vec &h2 = C.h[1], &r2 = C.r[1];
  Vec v = (C.r[2] - r2) + rotate(C.h[2], q3, c0 - C.r[2]);          // g_3 c0 - r_2
  double vh = dot(v, h2), vv = dot(v, v);
  double g1 = K.h1t - K.h1d - K.h12 * vh, g2 = K.tt - vv - K.dsq - 2.0 * K.d2 * vh;
  return K.dd * g1 * g1 + K.hh * g2 * g2 - K.dh * g1 * g2 - K.w2 * (vv - vh * vh);
}

// The real roots of the polynomial c[0] + c[1] x + ... + c[deg] x^deg (deg <= 4, c[deg] != 0)
// into roots, ascending; returns their number. Between consecutive real roots of p' (found
// the same way, to a relative `tol`: they only bound the intervals) p is monotonic: a sign
// change there holds one root (safeguarded Newton, to rounding); p near zero at a root of p'
// (relative 1e-9) is a double root. Quadratics by their formula.
inline int real_roots(const double* c, int deg, double* roots, double tol = 4e-16) {
  if (deg == 2) {
    double disc = c[1] * c[1] - 4.0 * c[2] * c[0];
    if (disc < -1e-9 * (c[1] * c[1] + std::fabs(4.0 * c[2] * c[0]))) return 0;
    double q = -0.5 * (c[1] + std::copysign(std::sqrt(std::max(0.0, disc)), c[1]));
    if (q == 0.0) {                                      // c[1] = c[0] = 0
      roots[0] = 0.0;
      return 1;
    }
    double x1 = q / c[2], x2 = c[0] / q;
    roots[0] = std::min(x1, x2);
    roots[1] = std::max(x1, x2);
    return disc > 0.0 ? 2 : 1;
  }
  double dc[4], crit[4], bound = 0.0;
  for (int i = 1; i <= deg; ++i) dc[i - 1] = i * c[i];
  for (int i = 0; i < deg; ++i) bound = std::max(bound, std::fabs(c[i] / c[deg]));
  bound += 1.0;                                          // Cauchy's bound on |roots|
  int nc = real_roots(dc, deg - 1, crit, 1e-10);
  auto value = [&](double x, double& scale) {
    double v = c[deg];
    scale = std::fabs(c[deg]);
    for (int i = deg - 1; i >= 0; --i) {
      v = v * x + c[i];
      scale = scale * std::fabs(x) + std::fabs(c[i]);
    }
    return v;
  };
  auto slope = [&](double x) {
    double v = dc[deg - 1];
    for (int i = deg - 2; i >= 0; --i) v = v * x + dc[i];
    return v;
  };
  double pts[6], val[6], sc;
  int m = 0;
  pts[m] = -bound;
  val[m++] = value(-bound, sc);
  for (int i = 0; i < nc; ++i)
    if (crit[i] > -bound && crit[i] < bound) {
      pts[m] = crit[i];
      val[m] = value(crit[i], sc);
      if (std::fabs(val[m]) <= 1e-9 * sc) val[m] = 0.0;    // touching zero: a double root
      ++m;
    }
  pts[m] = bound;
  val[m++] = value(bound, sc);
  int n = 0;
  for (int i = 0; i < m; ++i) {
    if (val[i] == 0.0 && (n == 0 || roots[n - 1] != pts[i])) roots[n++] = pts[i];
    if (i + 1 == m || val[i] == 0.0 || val[i + 1] == 0.0 || (val[i] < 0.0) == (val[i + 1] < 0.0))
      continue;
    double lo = pts[i], hi = pts[i + 1], flo = val[i], x = 0.5 * (lo + hi);
    for (int it = 0; it < 100; ++it) {
      double fx = value(x, sc);
      if (fx == 0.0) break;
      if ((fx < 0.0) == (flo < 0.0)) lo = x; else hi = x;
      double dx = slope(x), xn = dx != 0.0 ? x - fx / dx : 0.5 * (lo + hi);
      if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);    // Newton left the bracket: bisect
      bool done = std::fabs(xn - x) <= tol * std::max(1.0, std::fabs(x));   // a step within tol
      x = xn;
      if (done || hi - lo <= tol * std::max(1.0, std::fabs(x))) break;
    }
    roots[n++] = x;
  }
  return n;
}

// Pieper's equation's roots q_3 in [-pi, pi) with their (cos, sin): F sampled at five angles
// gives its coefficients (degree 2: exact), then u = tan((q_3 - x0) / 2), x0 turned so that
// F(x0 + pi), the quartic's leading coefficient, is the largest sample (no root at u = inf).
inline int pieper_roots(const Chain& C, const PieperConst& K, const Vec& c0, double* q3,
                        CS* cs) {
  constexpr int S = 5;
  static const struct Samples {                          // x_j = 2 pi j / 5: x_j, 2 x_j
    CS x[S], x2[S];
    Samples() {
      for (int j = 0; j < S; ++j) {
        x[j] = cs_of(TWO_PI * j / S);
        x2[j] = cs_of(2.0 * TWO_PI * j / S);
      }
    }
  } at;
  double F[S], a0 = 0.0, a1 = 0.0, b1 = 0.0, a2 = 0.0, b2 = 0.0;
  int top = 0;
  for (int j = 0; j < S; ++j) {
    const CS &e = at.x[j], &e2 = at.x2[j];
    F[j] = pieper_quadratic(C, K, c0, e);
    a0 += F[j] / S;
    a1 += 2.0 * F[j] * e.c / S;
    b1 += 2.0 * F[j] * e.s / S;
    a2 += 2.0 * F[j] * e2.c / S;
    b2 += 2.0 * F[j] * e2.s / S;
    if (std::fabs(F[j]) > std::fabs(F[top])) top = j;
  }
  if (F[top] == 0.0) return 0;
  // F(x0 + y) in y, x0 = x_top - pi
  CS r{-at.x[top].c, -at.x[top].s}, r2 = at.x2[top];
  double A1 = a1 * r.c + b1 * r.s, B1 = b1 * r.c - a1 * r.s;
  double A2 = a2 * r2.c + b2 * r2.s, B2 = b2 * r2.c - a2 * r2.s;
  // (1 + u^2)^2 F: cos y = (1 - u^2) / (1 + u^2), sin y = 2u / (1 + u^2), cos 2y, sin 2y
  double c[5] = {a0 + A1 + A2, 2.0 * B1 + 4.0 * B2, 2.0 * a0 - 6.0 * A2, 2.0 * B1 - 4.0 * B2,
                 a0 - A1 + A2};
  double u[4];
  int n = real_roots(c, 4, u);
  for (int j = 0; j < n; ++j) {
    double w = 1.0 + u[j] * u[j];
    CS y{(1.0 - u[j] * u[j]) / w, 2.0 * u[j] / w};
    cs[j] = {r.c * y.c - r.s * y.s, r.s * y.c + r.c * y.s};
    q3[j] = std::atan2(cs[j].s, cs[j].c);
  }
  return n;
}

inline long wrist_general(const Chain& C, const Motion& G, const double* seed, double* Q) {
  long k = 0;
  Vec c0 = meeting_point(C.r[3], C.h[3], C.r[4], C.h[4]);
  Vec ct = G(c0);
  PieperConst K = pieper_const(C, ct);
  double roots[4];
  CS rcs[4];
  int nr = pieper_roots(C, K, c0, roots, rcs);
  const Vec &h1 = C.h[0], &r1 = C.r[0], &h2 = C.h[1], &r2 = C.r[1];
  for (int j = 0; j < nr && k < MAX_SOLUTIONS; ++j) {
    CS cs[3];
    cs[2] = rcs[j];
    PieperRow e1, e2;
    pieper_rows(C, c0, ct, cs[2], e1, e2);
    double det = e1.a * e2.b - e2.a * e1.b;
    if (std::fabs(det) < 1e-14) continue;
    double x = (e1.g * e2.b - e2.g * e1.b) / det, y = (e1.a * e2.g - e2.a * e1.g) / det;
    double q2 = std::atan2(y, x), inv = 1.0 / std::sqrt(x * x + y * y);
    cs[1] = {x * inv, y * inv};
    Vec u = r2 + rotate(h2, cs[1], (C.r[2] - r2) + rotate(C.h[2], cs[2], c0 - C.r[2]));
    double q1 = sp1(u - r1, ct - r1, h1, seed[0], &cs[0]);
    arm_then_wrist(C, G, seed, q1, q2, roots[j], Q, k, cs);
  }
  return k;
}

// Axes 4, 5, 6 meet at c0 and axes 1 and 2 meet at s: g_1, g_2 keep s, so |g_3 c0 - s| =
// |c_t - s| gives q_3 (SP3), SP2 gives q_1 and q_2, then the wrist.
inline long wrist_1_2_intersecting(const Chain& C, const Motion& G, const double* seed,
                                   double* Q) {
  const Vec &c0 = C.c0, &s = C.s12, &h3 = C.h[2];
  Vec ct = G(c0);
  // every atan2 of the up to 4 arm solutions and their wrists, in one queue
  Atan2Queue A;
  Lazy t3[2];
  CS c3[2];
  int n3;
  if (C.prismatic[2]) {                      // |c0 + q3 h3 - s| = |c_t - s|: a quadratic
    Vec a = c0 - s;
    double B = dot(a, h3), D = B * B - dot(a, a) + dot(ct - s, ct - s);
    if (D < -1e-12) return 0;
    double root = std::sqrt(std::max(0.0, D));
    t3[0] = known(-B + root);
    t3[1] = known(-B - root);
    n3 = root > 0.0 ? 2 : 1;
  } else {                                   // SP3 with the chain's parts
    Vec e = ct - s;
    double c = C.sp3_den > 0.0 ? (C.sp3_sum - dot(e, e)) / C.sp3_den : 2.0;
    n3 = cosine(c, C.reach) ? pair_defer(C.sp3_y, C.sp3_x, c, A, t3, c3) : 0;
  }
  ArmsAndWrists arms;
  for (int b = 0; b < n3; ++b) {
    Vec x = C.prismatic[2] ? c0 + t3[b].offset * h3
                           : C.r[2] + rotate(h3, c3[b], c0 - C.r[2]);   // g_3 c0
    Lazy L1[2], L2[2];
    CS cs1[2], cs2[2];
    int n12 = sp2_defer(x - s, ct - s, C.h[0], C.h[1], seed[0], A, L1, L2, cs1, cs2, C.reach);
    for (int a = 0; a < n12; ++a) {
      CS cs[3] = {cs1[a], cs2[a], C.prismatic[2] ? CS{1.0, 0.0} : c3[b]};
      arms.add(C, G, L1[a], L2[a], t3[b], cs, seed[3], A);
    }
  }
  A.run();
  return arms.emit(A, seed, Q, C.n);
}

// Axes 2, 3, 4 parallel (direction h, signs s_i = h_i . h) and axes 5, 6 meeting at w0: UR
// and its clones, any offsets. g_2..g_4 keep h components: h . g_1^-1(w_t) = h . w0 gives q_1
// (SP4); h . R_1^T R_G h_6 = h . rot(h_5, q_5) h_6 gives q_5 (SP4); h^T R_1^T R_G =
// h^T R_5 R_6 gives q_6 (SP1); R_234 (an angle about h) and the point of axis 4 leave a planar
// 2R problem for q_2, q_3 (SP3, SP1), and q_4 = (angle - s_2 q_2 - s_3 q_3) / s_4.
inline long three_parallel(const Chain& C, const Motion& G, const double* seed, double* Q) {
  long n = C.n;
  const Vec& h = C.h[1];
  double s3 = dot(C.h[2], h) > 0 ? 1.0 : -1.0, s4 = dot(C.h[3], h) > 0 ? 1.0 : -1.0;
  Vec w0 = meeting_point(C.r[4], C.h[4], C.r[5], C.h[5]);
  Vec wt = G(w0), Rh6 = G.R * C.h[5];
  const Vec &h1 = C.h[0], &r1 = C.r[0], &h5 = C.h[4], &h6 = C.h[5];
  // every atan2 of the up to 8 solutions in one queue; each angle's (cos, sin) from its sides
  Atan2Queue A;
  Lazy t1[2], t5[2], t3[2];
  CS c1[2], c5[2], c3[2];
  struct Row {
    Lazy q1, q2, q3, q5, tau6, phi;             // tau6 = -q_6
  } rows[MAX_SOLUTIONS];
  long k = 0;
  int n1 = sp4_defer(wt - r1, h, h1, dot(h, w0 - r1), A, t1, c1, C.reach);
  Vec v = across(h);
  Vec hv = cross(h, v);
  for (int a = 0; a < n1; ++a) {
    Vec u = r1 + rotate(h1, -c1[a], wt - r1);                 // g_1^-1 w_t
    Vec g6 = rotate(h1, -c1[a], Rh6);                         // R_1^T R_G h_6
    Vec rhs = G.R.t(rotate(h1, c1[a], h));
    // R_G^T R_1 of v and of h x v: the basis across h that R_234's angle is read in
    Vec Bv = G.R.t(rotate(h1, c1[a], v)), Bhv = G.R.t(rotate(h1, c1[a], hv));
    int n5 = sp4_defer(h, h6, h5, dot(h, g6), A, t5, c5, C.reach);
    for (int b = 0; b < n5; ++b) {
      // R_6^T R_5^T h = R_G^T R_1 h
      CS c6, cphi;                                            // c6: the angle -q_6
      Lazy tau6 = sp1_defer(rotate(h5, -c5[b], h), rhs, h6, -seed[5], A, c6);
      // R_234 = R_1^T R_G R_6^T R_5^T: its angle about h turns v onto R_234 v (SP1, v and
      // h x v being a basis across h), R_234 v . b = (R_6^T R_5^T v) . (R_G^T R_1 b)
      Vec z = rotate(h6, c6, rotate(h5, -c5[b], v));
      double px = dot(z, Bv), py = dot(z, Bhv), pr = std::sqrt(px * px + py * py);
      Lazy phi = pr < 1e-12 ? known(0.0) : lazy(A.add(py, px));
      cphi = pr < 1e-12 ? CS{1.0, 0.0} : CS{px / pr, py / pr};
      Vec v4 = u - rotate(h, cphi, w0 - C.r[3]);              // where the point r_4 must go
      Vec r2v = level(C.r[1], h, v4);
      int n3 = sp3_defer(C.r[3] - C.r[2], r2v - C.r[2], C.h[2], norm(perp(v4 - C.r[1], h)), A,
                         t3, c3, C.reach);
      for (int c = 0; c < n3 && k < MAX_SOLUTIONS; ++c) {
        Vec x = C.r[2] + rotate(C.h[2], c3[c], C.r[3] - C.r[2]);   // g_3 r_4
        CS c2;
        rows[k++] = {t1[a], sp1_defer(x - C.r[1], v4 - C.r[1], h, seed[1], A, c2), t3[c],
                     t5[b], tau6, phi};
      }
    }
  }
  A.run();
  for (long j = 0; j < k; ++j) {
    const Row& r = rows[j];
    double* row = Q + n * j;
    double q2 = r.q2.of(A), q3 = r.q3.of(A);
    row[0] = r.q1.of(A);
    row[1] = q2;
    row[2] = q3;
    row[3] = (r.phi.of(A) - q2 - s3 * q3) * s4;
    row[4] = r.q5.of(A);
    row[5] = -r.tau6.of(A);
  }
  return k;
}

// R R P R with axes 1, 2, 4 parallel and the prismatic axis 3 along them (SCARA, Spong
// Example 3.3): q_3 from the height of the point of axis 4, a planar 2R problem for q_1, q_2
// (SP3, SP1), q_4 from the remaining angle about the common direction.
inline long scara(const Chain& C, const Motion& G, const double* seed, double* Q) {
  long n = C.n, k = 0;
  const Vec& h = C.h[0];
  double s2 = dot(C.h[1], h) > 0 ? 1.0 : -1.0, s4 = dot(C.h[3], h) > 0 ? 1.0 : -1.0;
  Vec w0 = C.r[3];
  Vec wt = G(w0);
  double q3 = (dot(h, wt - w0)) / dot(h, C.h[2]);
  Vec x0 = w0 + q3 * C.h[2];
  Vec r1w = level(C.r[0], h, wt);
  double t2[2];
  int n2 = sp3(x0 - C.r[1], r1w - C.r[1], C.h[1], norm(perp(wt - C.r[0], h)), t2);
  Vec v = across(h);
  double phi = sp1(v, G.R * v, h, 0.0);
  for (int b = 0; b < n2 && k < MAX_SOLUTIONS; ++b) {
    double* row = Q + n * k;
    Vec x = move(C, 1, t2[b], x0);
    double t1 = sp1(x - C.r[0], wt - C.r[0], h, seed[0]);
    row[0] = t1;
    row[1] = t2[b];
    row[2] = q3;
    row[3] = (phi - t1 - s2 * t2[b]) * s4;
    ++k;
  }
  return k;
}

// R P P with the first prismatic axis along the revolute one and the second across it
// (Spong's cylindrical arm, Example 3.2): q_2 from the height, q_3 from the distance to axis
// 1 (a quadratic), q_1 (SP1). The end frame's origin is placed; its orientation follows q_1.
inline long cylindrical(const Chain& C, const Motion& G, const double* seed, double* Q) {
  long n = C.n, k = 0;
  const Vec &h1 = C.h[0], &r1 = C.r[0];
  Vec p0 = {C.M[3], C.M[7], C.M[11]};
  Vec pt = G(p0);
  double q2 = dot(h1, pt - p0) / dot(h1, C.h[1]);
  Vec a = perp(p0 + q2 * C.h[1] - r1, h1), b = perp(C.h[2], h1);
  double D2 = dot(perp(pt - r1, h1), perp(pt - r1, h1));
  double A = dot(b, b), B = dot(a, b), Cc = dot(a, a) - D2;
  double disc = B * B - A * Cc;
  if (A < 1e-20 || disc < -1e-12) return 0;
  double root = std::sqrt(std::max(0.0, disc));
  for (double q3 : {(-B + root) / A, (-B - root) / A}) {
    if (k == 1 && root == 0.0) break;
    double* row = Q + n * k;
    Vec x = p0 + q2 * C.h[1] + q3 * C.h[2];
    row[0] = sp1(x - r1, pt - r1, h1, seed[0]);
    row[1] = q2;
    row[2] = q3;
    ++k;
  }
  return k;
}

// P P P: p_t = p_0 + q_1 h_1 + q_2 h_2 + q_3 h_3, a 3 x 3 linear system (Cramer's rule).
inline long cartesian(const Chain& C, const Motion& G, double* Q) {
  Vec p0 = {C.M[3], C.M[7], C.M[11]};
  Vec d = G(p0) - p0;
  const Vec &a = C.h[0], &b = C.h[1], &c = C.h[2];
  double det = dot(a, cross(b, c));
  if (std::fabs(det) < 1e-12) return 0;
  Q[0] = dot(d, cross(b, c)) / det;
  Q[1] = dot(a, cross(d, c)) / det;
  Q[2] = dot(a, cross(b, d)) / det;
  return 1;
}

}  // namespace dhk
