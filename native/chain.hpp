// Chapter 3 kernels: the link transform A_i (eq. 3.10), the FK product (eq. 3.3, 3.5) and the
// geometric Jacobian, over the model's packed DH table.
#pragma once

#include <cstring>

#include "transforms.hpp"
#include "trig.hpp"

namespace dhk {

// Layout of Robot.kernel_pack: n rows of ROW_SIZE DH values (a, cos alpha, sin alpha, d,
// theta offset, prismatic flag), the 4 x 4 tool transform, then the flags modified, has_tool.
constexpr long ROW_SIZE = 6;
constexpr long PRISMATIC_COLUMN = 5;
constexpr long TOOL_SIZE = 16;
constexpr long PACK_EXTRA = TOOL_SIZE + 2;

inline long pack_size(long n) { return ROW_SIZE * n + PACK_EXTRA; }
inline long n_frames(long n, bool has_tool) { return n + 1 + (has_tool ? 1 : 0); }

struct Model {
  long n;
  const double* params;   // (n, ROW_SIZE)
  bool modified;
  const double* T_tool;   // (4, 4)
  bool has_tool;
  long frames() const { return n_frames(n, has_tool); }
  const double* row(long i) const { return params + ROW_SIZE * i; }
  bool prismatic(long i) const { return params[ROW_SIZE * i + PRISMATIC_COLUMN] != 0.0; }
};

inline Model unpack(long n, const double* packed) {
  long rows = ROW_SIZE * n;
  return Model{n, packed, packed[rows + TOOL_SIZE] != 0.0, packed + rows,
               packed[rows + TOOL_SIZE + 1] != 0.0};
}

// A_i(q) into A (4 x 4). Standard (Spong eq. 3.10): Rot_{z,theta} Trans_{z,d} Trans_{x,a}
// Rot_{x,alpha}. Modified (Craig): Rot_{x,alpha} Trans_{x,a} Rot_{z,theta} Trans_{z,d}, the
// row's a and alpha being a_{i-1}, alpha_{i-1} (the product of Example 2.10).
// Rows 0-2 of a standard A_i (eq. 3.10) with DH angle theta given by (cos, sin) and offset d
// (the row's d, or d + q for a prismatic joint); A has room for 12 or more. V: double, or the
// closed forms' four lanes (trig::V4), one target's A_i in each.
template <class V>
DHK_INLINE void dh_matrix_cs(V ct, V st, double d, const double* __restrict row,
                             V* __restrict A) {
  double a = row[0], ca = row[1], sa = row[2];
  A[0] = ct;                   A[1] = -st * ca;           A[2] = st * sa;
  A[3] = a * ct;               A[4] = st;                 A[5] = ct * ca;
  A[6] = -ct * sa;             A[7] = a * st;             A[8] = trig::splat<V>(0.0);
  A[9] = trig::splat<V>(sa);   A[10] = trig::splat<V>(ca); A[11] = trig::splat<V>(d);
}

inline void dh_matrix(double q, const double* __restrict row, bool modified,
                      double* __restrict A) {
  double a = row[0], ca = row[1], sa = row[2], d = row[3], theta = row[4];
  if (row[PRISMATIC_COLUMN] != 0.0) d = d + q;
  else theta = theta + q;
  double ct = std::cos(theta), st = std::sin(theta);
  if (modified) {
    A[0] = ct;      A[1] = -st;     A[2] = 0.0;  A[3] = a;
    A[4] = st * ca; A[5] = ct * ca; A[6] = -sa;  A[7] = -sa * d;
    A[8] = st * sa; A[9] = ct * sa; A[10] = ca;  A[11] = ca * d;
  } else {
    dh_matrix_cs(ct, st, d, row, A);
  }
  A[12] = 0.0; A[13] = 0.0; A[14] = 0.0; A[15] = 1.0;
}

// Rows 0-2 of P B for homogeneous transforms (eq. 2.62), of doubles or of lanes (V4);
// out must not alias P or B.
template <class V>
DHK_INLINE void affine_rows(const V* __restrict P, const V* __restrict B, V* __restrict out) {
  for (int r = 0; r < 3; ++r) {
    V p0 = P[4 * r], p1 = P[4 * r + 1], p2 = P[4 * r + 2];
    for (int c = 0; c < 4; ++c) out[4 * r + c] = p0 * B[c] + p1 * B[4 + c] + p2 * B[8 + c];
    out[4 * r + 3] += P[4 * r + 3];
  }
}

// out = P B for homogeneous transforms (eq. 2.62); out must not alias P or B.
inline void affine_product(const double* __restrict P, const double* __restrict B,
                           double* __restrict out) {
  affine_rows(P, B, out);
  out[12] = 0.0; out[13] = 0.0; out[14] = 0.0; out[15] = 1.0;
}

// out = P A_i(q) without forming A_i: the products of eq. 3.10 (or the modified form) written
// out per row, a third fewer operations than dh_matrix then affine_product. out must not
// alias P.
// One row (p0, p1, p2, p3) of P times A_i, in place, theta given by (ct, st) and the link's
// offset d (d + q if prismatic). Lane type as trig's: a double (link_product_cs, row by row)
// or the three rows at once (fk_check_end), the same operations either way.
// The link's (ct, st, d) are doubles, or lanes as p's (four candidates' own, fk_check_ends).
template <class V, class S = double>
DHK_INLINE void link_step(V& p0, V& p1, V& p2, V& p3, S ct, S st, S d,
                          const double* __restrict row, bool modified) {
  double a = row[0], ca = row[1], sa = row[2];
  if (modified) {      // A = [ct -st 0 a; st ca, ct ca, -sa, -sa d; st sa, ct sa, ca, ca d]
    V u = p1 * ca + p2 * sa, w = p2 * ca - p1 * sa;
    V x = p0 * ct + u * st;
    p1 = u * ct - p0 * st;
    p3 = p0 * a + w * d + p3;
    p0 = x;
    p2 = w;
  } else {             // A = [ct, -st ca, st sa, a ct; st, ct ca, -ct sa, a st; 0 sa ca d]
    V x = p0 * ct + p1 * st, u = p1 * ct - p0 * st;
    V z = p2 * ca - u * sa;
    p1 = u * ca + p2 * sa;
    p3 = x * a + p2 * d + p3;
    p0 = x;
    p2 = z;
  }
}

// link_product with theta given by (ct, st) and the link's offset d (d + q if prismatic).
inline void link_product_cs(const double* __restrict P, double ct, double st, double d,
                            const double* __restrict row, bool modified,
                            double* __restrict out) {
  for (int r = 0; r < 3; ++r) {
    double p0 = P[4 * r], p1 = P[4 * r + 1], p2 = P[4 * r + 2], p3 = P[4 * r + 3];
    link_step(p0, p1, p2, p3, ct, st, d, row, modified);
    double* o = out + 4 * r;
    o[0] = p0;
    o[1] = p1;
    o[2] = p2;
    o[3] = p3;
  }
  out[12] = 0.0; out[13] = 0.0; out[14] = 0.0; out[15] = 1.0;
}

// theta and d of joint value q on a link's row (eq. 3.10: q is theta or d, plus the row's).
inline void link_variables(double q, const double* row, double& theta, double& d) {
  theta = row[4];
  d = row[3];
  if (row[PRISMATIC_COLUMN] != 0.0) d = d + q;
  else theta = theta + q;
}

inline void link_product(const double* __restrict P, double q, const double* __restrict row,
                         bool modified, double* __restrict out) {
  double theta, d;
  link_variables(q, row, theta, d);
  link_product_cs(P, std::cos(theta), std::sin(theta), d, row, modified, out);
}

// Index of the first non-finite entry of x, or -1.
inline long first_bad(const double* x, long size) {
  for (long i = 0; i < size; ++i)
    if (!std::isfinite(x[i])) return i;
  return -1;
}

// frames (m, 4, 4) = T_0^0 = I, T_1^0 .. T_n^0 (eq. 3.3, 3.5), then the tool.
inline void fk_into(const double* q, const Model& M, double* frames) {
  for (int k = 0; k < 16; ++k) frames[k] = (k % 5 == 0) ? 1.0 : 0.0;
  for (long i = 0; i < M.n; ++i)
    link_product(frames + 16 * i, q[i], M.row(i), M.modified, frames + 16 * (i + 1));
  if (M.has_tool) affine_product(frames + 16 * M.n, M.T_tool, frames + 16 * (M.n + 1));
}

// Column i of the geometric Jacobian for the end point p: (z x (p - o), z) for a revolute
// joint and (z, 0) for a prismatic one, z and o the joint's axis and a point on it (Spong sec.
// 4.6), into col (6). Lane type as link_step's: doubles, or four candidates (ik/polish.hpp).
template <class V>
DHK_INLINE void jacobian_column(const V* z, const V* o, const V* p, bool prismatic, V* col) {
  if (prismatic) {
    for (int r = 0; r < 3; ++r) {
      col[r] = z[r];
      col[3 + r] = trig::splat<V>(0.0);
    }
    return;
  }
  for (int r = 0; r < 3; ++r) col[3 + r] = z[r];
  V rx = p[0] - o[0], ry = p[1] - o[1], rz = p[2] - o[2];
  col[0] = z[1] * rz - z[2] * ry;
  col[1] = z[2] * rx - z[0] * rz;
  col[2] = z[0] * ry - z[1] * rx;
}

// Geometric Jacobian J (6, n) at the origin of the last frame, from all frames: each joint's
// jacobian_column with z and o of z_{i-1}, o_{i-1} (frame i - 1) under the standard
// convention, z_i, o_i (frame i) under the modified one.
inline void jacobian_into(const double* frames, long m, const Model& M, double* J) {
  long n = M.n;
  const double* E = frames + 16 * (m - 1);
  double p[3] = {E[3], E[7], E[11]};
  for (long i = 0; i < n; ++i) {
    const double* F = frames + 16 * (M.modified ? i + 1 : i);
    double z[3] = {F[2], F[6], F[10]}, o[3] = {F[3], F[7], F[11]}, col[6];
    jacobian_column(z, o, p, M.prismatic(i), col);
    for (int r = 0; r < 6; ++r) J[r * n + i] = col[r];
  }
}

// J of q into J (6, n); in_tool_frame: both halves in the end frame, [R^T 0; 0 R^T] J.
// frames (m, 4, 4) and tmp (6, n) are scratch.
inline void jacobian_of(const double* q, const Model& M, bool in_tool_frame, double* frames,
                        double* tmp, double* J) {
  long m = M.frames(), n = M.n;
  fk_into(q, M, frames);
  if (!in_tool_frame) {
    jacobian_into(frames, m, M, J);
    return;
  }
  jacobian_into(frames, m, M, tmp);
  const double* E = frames + 16 * (m - 1);
  for (int h = 0; h < 2; ++h)
    for (int r = 0; r < 3; ++r)
      for (long c = 0; c < n; ++c)
        J[(3 * h + r) * n + c] = (E[r] * tmp[3 * h * n + c] + E[4 + r] * tmp[(3 * h + 1) * n + c]
                                  + E[8 + r] * tmp[(3 * h + 2) * n + c]);
}

}  // namespace dhk
