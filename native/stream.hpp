// The values the node streams for one joint vector, and the patching of pre-serialized
// messages with them (dh_kinematics.outputs, dh_kinematics.ros.writers).
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

#include "chain.hpp"
#include "transforms.hpp"

namespace dhk {

constexpr long VALUE_COLUMNS = 7;     // x, y, z, qx, qy, qz, qw

// x, y, z, qx, qy, qz, qw (REP 103, w >= 0) of the transform T into out (7).
inline void pose_row(const double* T, double* out) {
  out[0] = T[3]; out[1] = T[7]; out[2] = T[11];
  quaternion_from_matrix(m4(T), out + 3);
}

// The rows of a URDF tree's movable joints (dh_kinematics.tree): row r is
// T_parent^child = O_r M_r(v) with v = multiplier_r q[var_r] + offset_r (a mimic joint's; 1, 0
// for an independent one) and M_r the rotation R_{u,v} about the unit axis u (Rodrigues, eq.
// 2.46) or, for a prismatic joint, the translation v u. motion_r = (u, multiplier, offset).
struct TreeRows {
  long k = 0;
  const int64_t* var = nullptr;
  const int64_t* kind = nullptr;      // 0 revolute, 1 prismatic
  const double* motion = nullptr;     // (k, 5)
  const double* origin = nullptr;     // (k, 4, 4)
};

inline void tree_matrix(const double* q, const TreeRows& t, long r, double* T) {
  const double* u = t.motion + 5 * r;
  const double* O = t.origin + 16 * r;
  double v = u[3] * q[t.var[r]] + u[4];
  if (t.kind[r] == 0) {
    double R[9];
    matrix_from_axis_angle(u, v, w3(R));
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j)
        T[4 * i + j] = O[4 * i] * R[j] + O[4 * i + 1] * R[3 + j] + O[4 * i + 2] * R[6 + j];
      T[4 * i + 3] = O[4 * i + 3];
    }
  } else {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) T[4 * i + j] = O[4 * i + j];
      T[4 * i + 3] = O[4 * i + 3] + (O[4 * i] * u[0] + O[4 * i + 1] * u[1] +
                                     O[4 * i + 2] * u[2]) * v;
    }
  }
  T[12] = T[13] = T[14] = 0.0;
  T[15] = 1.0;
}

inline void tree_row(const double* q, const TreeRows& t, long r, double* out) {
  double T[16];
  tree_matrix(q, t, r, T);
  pose_row(T, out);
}

// The pose in the root of every link of a URDF tree (the collision model's links,
// dh_kinematics.collision.links): links[0] is the root, links[i] = links[parent[i]] S_i for
// i > 0 with parent[i] < i and S_i the /tf row row[i] (L A_j(q_j) R of the chain's k rows, then
// the tree's) or, where row[i] < 0, the fixed transform fixed[i]; into out (L, 4, 4).
inline void link_poses(const double* q, const Model& M, const int64_t* tf_joint, long k,
                       const double* tf_left, const double* tf_right, const TreeRows& t,
                       const int64_t* parent, const int64_t* row, const double* fixed, long L,
                       double* out) {
  std::vector<double> A(16 * M.n);
  for (long i = 0; i < M.n; ++i) dh_matrix(q[i], M.row(i), M.modified, A.data() + 16 * i);
  for (int e = 0; e < 16; ++e) out[e] = e % 5 == 0 ? 1.0 : 0.0;
  double S[16], LA[16];
  for (long i = 1; i < L; ++i) {
    const double* step = S;
    long r = row[i];
    if (r < 0) {
      step = fixed + 16 * i;
    } else if (r < k) {
      affine_product(tf_left + 16 * r, A.data() + 16 * tf_joint[r], LA);
      affine_product(LA, tf_right + 16 * r, S);
    } else {
      tree_matrix(q, t, r - k, S);
    }
    affine_product(out + 16 * parent[i], step, out + 16 * i);
  }
}

// /tf row r = L_r A_j(q_j) R_r with j = tf_joint[r] (A_j of eq. 3.10; L and R constant) into
// tf (k, 7), then the tree's rows into tf (k + t.k, 7), and the poses T_1^0 .. T_n^0 (and the
// tool), eq. 3.3, into poses (m - 1, 7). tf_joint[r] must be in [0, n), t.var in [0, len q);
// q's first n values are the chain's. A model with n = 0 (a tree without a chain) has no
// chain rows and no poses. With joint velocities qd (n,), the end frame's twist J(q) qd
// (v, omega in the base frame, at the end frame's origin) into twist (6), from the same FK.
inline void stream_values(const double* q, const Model& M, const int64_t* tf_joint, long k,
                          const double* tf_left, const double* tf_right, const TreeRows& t,
                          double* tf, double* poses, const double* qd = nullptr,
                          double* twist = nullptr) {
  long n = M.n;
  for (long r = 0; r < t.k; ++r) tree_row(q, t, r, tf + VALUE_COLUMNS * (k + r));
  if (n == 0) return;
  long m = M.frames();
  std::vector<double> A(16 * n), frames(16 * m);
  double LA[16], LAR[16];
  for (long i = 0; i < n; ++i) dh_matrix(q[i], M.row(i), M.modified, A.data() + 16 * i);
  for (long r = 0; r < k; ++r) {
    affine_product(tf_left + 16 * r, A.data() + 16 * tf_joint[r], LA);
    affine_product(LA, tf_right + 16 * r, LAR);
    pose_row(LAR, tf + VALUE_COLUMNS * r);
  }
  fk_into(q, M, frames.data());                     // the one FK product
  for (long f = 1; f < m; ++f) pose_row(frames.data() + 16 * f, poses + VALUE_COLUMNS * (f - 1));
  if (!qd) return;
  std::vector<double> J(6 * n);
  jacobian_into(frames.data(), m, M, J.data());
  for (int r = 0; r < 6; ++r) {
    double v = 0.0;
    for (long i = 0; i < n; ++i) v += J[r * n + i] * qd[i];
    twist[r] = v;
  }
}

// out = template with row rows[i] of values (width doubles each, little-endian host: 7 for a
// pose row, 6 for a twist) at byte row_at[i] and the stamp (int32 sec as two's complement,
// uint32 nanosec) at each stamp_at[j]. Offsets are checked by the caller.
inline void patch(const uint8_t* tmpl, long size, const int64_t* row_at, const int64_t* rows,
                  long n_rows, const double* values, long width, const int64_t* stamp_at,
                  long n_stamps, int64_t sec, int64_t nanosec, uint8_t* out) {
  std::memcpy(out, tmpl, size);
  for (long i = 0; i < n_rows; ++i)
    std::memcpy(out + row_at[i], values + width * rows[i], 8 * width);
  uint32_t st[2] = {static_cast<uint32_t>(sec), static_cast<uint32_t>(nanosec)};
  for (long j = 0; j < n_stamps; ++j) std::memcpy(out + stamp_at[j], st, 8);
}

}  // namespace dhk
