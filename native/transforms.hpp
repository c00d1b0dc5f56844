// Chapter 2 element kernels: SO(3) / SE(3) checks and the conversions, one formula each.
//
// Matrices are row-major views; the formulas and their equation numbers are documented on the
// Python functions of dh_kinematics.transforms that call these. Operation order follows the
// written formulas exactly (no fused multiply-add: built with -ffp-contract=off).
#pragma once

#include <algorithm>
#include <cmath>

namespace dhk {

// Read-only and writable row-major matrix views (a 3 x 3 block of a 4 x 4 has stride 4).
struct CMat {
  const double* p;
  long s;
  double operator()(long r, long c) const { return p[r * s + c]; }
};
struct Mat {
  double* p;
  long s;
  double& operator()(long r, long c) const { return p[r * s + c]; }
  operator CMat() const { return CMat{p, s}; }
};
inline CMat m3(const double* p) { return CMat{p, 3}; }
inline CMat m4(const double* p) { return CMat{p, 4}; }
inline Mat w3(double* p) { return Mat{p, 3}; }
inline Mat w4(double* p) { return Mat{p, 4}; }

inline bool all_finite(const double* x, long n) {
  for (long i = 0; i < n; ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}

// Whether every entry of the r x c block of M is finite, without a branch per entry:
// x - x is 0 for a finite x, NaN for an infinite or NaN one.
inline bool block_finite(CMat M, int r, int c) {
  double z = 0.0;
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) z += M(i, j) - M(i, j);
  return z == 0.0;
}

// rotation_ok for a block already known to be finite.
inline bool finite_rotation_ok(CMat R, double tol) {
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) {
      double s = R(0, i) * R(0, j) + R(1, i) * R(1, j) + R(2, i) * R(2, j);
      if (std::fabs(s - (i == j ? 1.0 : 0.0)) > tol) return false;
    }
  double det = (R(0, 0) * (R(1, 1) * R(2, 2) - R(1, 2) * R(2, 1))
                - R(0, 1) * (R(1, 0) * R(2, 2) - R(1, 2) * R(2, 0))
                + R(0, 2) * (R(1, 0) * R(2, 1) - R(1, 1) * R(2, 0)));
  return det >= 0.0;
}

// True if R is finite, orthonormal within tol and has det >= 0.
inline bool rotation_ok(CMat R, double tol) {
  return block_finite(R, 3, 3) && finite_rotation_ok(R, tol);
}

// x, y, z, w of R (Shepperd's branch on the largest of trace and diagonal), canonical sign:
// w >= 0, and for w = 0 the largest of |x|, |y|, |z| positive.
inline void quaternion_from_matrix(CMat R, double* q) {
  double r11 = R(0, 0), r22 = R(1, 1), r33 = R(2, 2);
  double tr = r11 + r22 + r33;
  double x, y, z, w, t;
  if (tr >= r11 && tr >= r22 && tr >= r33) {
    t = 2.0 * std::sqrt(std::max(1.0 + tr, 0.0));
    x = (R(2, 1) - R(1, 2)) / t; y = (R(0, 2) - R(2, 0)) / t;
    z = (R(1, 0) - R(0, 1)) / t; w = 0.25 * t;
  } else if (r11 >= r22 && r11 >= r33) {
    t = 2.0 * std::sqrt(std::max(1.0 + 2.0 * r11 - tr, 0.0));
    x = 0.25 * t; y = (R(1, 0) + R(0, 1)) / t; z = (R(2, 0) + R(0, 2)) / t;
    w = (R(2, 1) - R(1, 2)) / t;
  } else if (r22 >= r33) {
    t = 2.0 * std::sqrt(std::max(1.0 + 2.0 * r22 - tr, 0.0));
    x = (R(1, 0) + R(0, 1)) / t; y = 0.25 * t; z = (R(2, 1) + R(1, 2)) / t;
    w = (R(0, 2) - R(2, 0)) / t;
  } else {
    t = 2.0 * std::sqrt(std::max(1.0 + 2.0 * r33 - tr, 0.0));
    x = (R(2, 0) + R(0, 2)) / t; y = (R(2, 1) + R(1, 2)) / t; z = 0.25 * t;
    w = (R(1, 0) - R(0, 1)) / t;
  }
  double big = x;
  if (std::fabs(y) > std::fabs(big)) big = y;
  if (std::fabs(z) > std::fabs(big)) big = z;
  if (w < 0.0 || (w == 0.0 && big < 0.0)) { x = -x; y = -y; z = -z; w = -w; }
  q[0] = x; q[1] = y; q[2] = z; q[3] = w;
}

inline void matrix_from_quaternion(const double* q, Mat R) {
  double x = q[0], y = q[1], z = q[2], w = q[3];
  R(0, 0) = 1.0 - 2.0 * (y * y + z * z);
  R(0, 1) = 2.0 * (x * y - w * z);
  R(0, 2) = 2.0 * (x * z + w * y);
  R(1, 0) = 2.0 * (x * y + w * z);
  R(1, 1) = 1.0 - 2.0 * (x * x + z * z);
  R(1, 2) = 2.0 * (y * z - w * x);
  R(2, 0) = 2.0 * (x * z - w * y);
  R(2, 1) = 2.0 * (y * z + w * x);
  R(2, 2) = 1.0 - 2.0 * (x * x + y * y);
}

// q(t) from q0 (t = 0) to q1 (t = 1) on the shorter arc (slerp): sin((1 - t) W) / sin W q0 +
// sin(t W) / sin W q1 with cos W = |q0 . q1|, q1 negated first when q0 . q1 < 0; linear
// interpolation when sin W < 1e-9 (q0 and q1 one rotation); renormalized.
inline void quaternion_slerp(const double* q0, const double* q1, double t, double* q) {
  double dot = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3];
  double sign = dot < 0.0 ? -1.0 : 1.0;
  double omega = std::acos(std::min(std::fabs(dot), 1.0));
  double so = std::sin(omega), a, b;
  if (so < 1e-9) {
    a = 1.0 - t;
    b = t;
  } else {
    a = std::sin((1.0 - t) * omega) / so;
    b = std::sin(t * omega) / so;
  }
  b *= sign;
  double norm2 = 0.0;
  for (int i = 0; i < 4; ++i) {
    q[i] = a * q0[i] + b * q1[i];
    norm2 += q[i] * q[i];
  }
  double inv = 1.0 / std::sqrt(norm2);
  for (int i = 0; i < 4; ++i) q[i] *= inv;
}

// The steps of straight lines between poses (dh_kinematics.motion.interpolate): segment s from
// (p[s], quat[s]) to (p[s + 1], quat[s + 1]) in steps[s] steps, step i of it at t = i / steps[s]
// (i = 1 .. steps[s]): position (1 - t) p_a + t p_b, rotation slerp(quat_a, quat_b, t). Into T
// (sum of steps, 4, 4).
inline void transforms_along_segments(const double* p, const double* quat, const long* steps,
                                      long W, double* T) {
  for (long s = 0; s < W; ++s) {
    const double *pa = p + 3 * s, *pb = pa + 3, *qa = quat + 4 * s, *qb = qa + 4;
    for (long i = 1; i <= steps[s]; ++i, T += 16) {
      double t = double(i) / double(steps[s]), q[4];
      quaternion_slerp(qa, qb, t, q);
      matrix_from_quaternion(q, w4(T));
      for (int r = 0; r < 3; ++r) T[4 * r + 3] = (1.0 - t) * pa[r] + t * pb[r];
      T[12] = T[13] = T[14] = 0.0;
      T[15] = 1.0;
    }
  }
}

// out = kx, ky, kz, theta with theta = atan2(|v| / 2, (Tr R - 1) / 2); for theta > pi/2 the
// axis comes from the symmetric part (R + R^T) / 2 - c I = (1 - c) k k^T, its sign from v.
inline void axis_angle_from_matrix(CMat R, double* out) {
  double vx = R(2, 1) - R(1, 2), vy = R(0, 2) - R(2, 0), vz = R(1, 0) - R(0, 1);
  double c = 0.5 * (R(0, 0) + R(1, 1) + R(2, 2) - 1.0);
  double vn = std::sqrt(vx * vx + vy * vy + vz * vz);
  double theta = std::atan2(0.5 * vn, c);
  double kx, ky, kz;
  if (c >= 0.0) {
    if (vn > 0.0) { kx = vx / vn; ky = vy / vn; kz = vz / vn; }
    else { kx = 0.0; ky = 0.0; kz = 1.0; }
  } else {
    double d0 = R(0, 0) - c, d1 = R(1, 1) - c, d2 = R(2, 2) - c;
    if (d0 >= d1 && d0 >= d2) {
      kx = d0; ky = 0.5 * (R(1, 0) + R(0, 1)); kz = 0.5 * (R(2, 0) + R(0, 2));
    } else if (d1 >= d2) {
      kx = 0.5 * (R(0, 1) + R(1, 0)); ky = d1; kz = 0.5 * (R(2, 1) + R(1, 2));
    } else {
      kx = 0.5 * (R(0, 2) + R(2, 0)); ky = 0.5 * (R(1, 2) + R(2, 1)); kz = d2;
    }
    double n = std::sqrt(kx * kx + ky * ky + kz * kz);
    kx = kx / n; ky = ky / n; kz = kz / n;
    if (kx * vx + ky * vy + kz * vz < 0.0) { kx = -kx; ky = -ky; kz = -kz; }
  }
  out[0] = kx; out[1] = ky; out[2] = kz; out[3] = theta;
}

// Rodrigues' formula R_{k,theta} (eq. 2.46) for the normalized k (k = z when |k| < 1e-12).
inline void matrix_from_axis_angle(const double* k, double theta, Mat R) {
  double n = std::sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
  double kx, ky, kz;
  if (n < 1e-12) { kx = 0.0; ky = 0.0; kz = 1.0; }
  else { kx = k[0] / n; ky = k[1] / n; kz = k[2] / n; }
  double c = std::cos(theta), s = std::sin(theta);
  double v = 1.0 - c;
  R(0, 0) = kx * kx * v + c;
  R(0, 1) = kx * ky * v - kz * s;
  R(0, 2) = kx * kz * v + ky * s;
  R(1, 0) = kx * ky * v + kz * s;
  R(1, 1) = ky * ky * v + c;
  R(1, 2) = ky * kz * v - kx * s;
  R(2, 0) = kx * kz * v - ky * s;
  R(2, 1) = ky * kz * v + kx * s;
  R(2, 2) = kz * kz * v + c;
}

// phi, theta in [0, pi], psi of R = R_{z,phi} R_{y,theta} R_{z,psi} (eq. 2.27-2.38); phi = 0
// where |(r13, r23)| < singular_tol.
inline void euler_zyz_from_matrix(CMat R, double singular_tol, double* out) {
  double r13 = R(0, 2), r23 = R(1, 2);
  double phi = std::hypot(r13, r23) < singular_tol ? 0.0 : std::atan2(r23, r13);
  double cf = std::cos(phi), sf = std::sin(phi);
  out[0] = phi;
  out[1] = std::atan2(std::fabs(cf * r13 + sf * r23), R(2, 2));
  out[2] = std::atan2(cf * R(1, 0) - sf * R(0, 0), cf * R(1, 1) - sf * R(0, 1));
}

inline void matrix_from_euler_zyz(const double* a, Mat R) {
  double cf = std::cos(a[0]), sf = std::sin(a[0]);
  double ct = std::cos(a[1]), st = std::sin(a[1]);
  double cp = std::cos(a[2]), sp = std::sin(a[2]);
  R(0, 0) = cf * ct * cp - sf * sp;
  R(0, 1) = -cf * ct * sp - sf * cp;
  R(0, 2) = cf * st;
  R(1, 0) = sf * ct * cp + cf * sp;
  R(1, 1) = -sf * ct * sp + cf * cp;
  R(1, 2) = sf * st;
  R(2, 0) = -st * cp;
  R(2, 1) = st * sp;
  R(2, 2) = ct;
}

// T^-1 = [R^T, -R^T p; 0, 1] (eq. 2.64); out must not alias T.
inline void invert_transform(CMat T, Mat out) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out(i, j) = T(j, i);
    out(i, 3) = -(T(0, i) * T(0, 3) + T(1, i) * T(1, 3) + T(2, i) * T(2, 3));
    out(3, i) = 0.0;
  }
  out(3, 3) = 1.0;
}

inline bool transform_ok(CMat T, double tol) {
  return block_finite(T, 4, 4) && std::fabs(T(3, 0)) <= tol && std::fabs(T(3, 1)) <= tol &&
         std::fabs(T(3, 2)) <= tol && std::fabs(T(3, 3) - 1.0) <= tol &&
         finite_rotation_ok(T, tol);
}

}  // namespace dhk
