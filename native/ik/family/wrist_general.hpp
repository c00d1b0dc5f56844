// The wrist_general family in axis form: Pieper's general case: axes 4, 5, 6 meeting, any
// positioning arm (a quartic).
#pragma once

#include "ik/wrist.hpp"

namespace dhk {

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
    if (disc < -EPS * (c[1] * c[1] + std::fabs(4.0 * c[2] * c[0]))) return 0;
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
  int nc = real_roots(dc, deg - 1, crit, ROOT_BRACKET);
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
      if (std::fabs(val[m]) <= EPS * sc) val[m] = 0.0;    // touching zero: a double root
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
    if (std::fabs(det) < PIEPER_DET) continue;
    double x = (e1.g * e2.b - e2.g * e1.b) / det, y = (e1.a * e2.g - e2.a * e1.g) / det;
    double q2 = std::atan2(y, x), inv = 1.0 / std::sqrt(x * x + y * y);
    cs[1] = {x * inv, y * inv};
    Vec u = r2 + rotate(h2, cs[1], (C.r[2] - r2) + rotate(C.h[2], cs[2], c0 - C.r[2]));
    double q1 = sp1(u - r1, ct - r1, h1, seed[0], &cs[0]);
    arm_then_wrist(C, G, seed, q1, q2, roots[j], Q, k, cs);
  }
  return k;
}

}  // namespace dhk
