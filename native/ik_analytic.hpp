// Closed-form IK: every solution of a pose, shifted into the limits and checked with FK.
//
// The derivations are in docs/closed_forms.md; dh_kinematics.ik.families recognises the
// structures and dh_kinematics.ik.route chooses a robot's plan, whose code selects the kernel
// here. Candidates are joint values q (not DH angles): q_i = theta_i - theta offset_i for a
// revolute joint and q_i = d_i - d offset_i for a prismatic one. Th is a (MAX_SOLUTIONS, n)
// row-major table of DH angles (or d_3 for a prismatic joint 3).
#pragma once

#include "ik_geometric.hpp"
#include "ik/common.hpp"
#include "ik/lanes.hpp"
#include "ik/ur.hpp"
#include "tolerances.hpp"

namespace dhk {

// What a closed-form kernel reads the arm from, chosen by dh_kinematics.ik.route with the
// family: the robot's own DH table, the standard table rebuilt from its axes (the pack's
// canonical model), that table of the chain read from the end (T_0_end^-1; joint i is
// -q_{n+1-i}), or the joint axes themselves (the geometric kernels of ik_geometric.hpp).
enum Source : long { OWN_TABLE = 0, REBUILT_TABLE = 1, REVERSED_TABLE = 2, AXES = 3 };
constexpr const char* SOURCE_NAMES[] = {"table", "rebuilt", "reversed", "axes"};
constexpr long SOURCE_COUNT = sizeof(SOURCE_NAMES) / sizeof(SOURCE_NAMES[0]);
constexpr long from(Source s) { return 1L << s; }

// The closed forms, one row each: the name dh_kinematics.ik.families gives its recognizer,
// the code the plan carries, the joints the kernel reads and the sources it solves from.
// The extension exports the table as FAMILIES, the sources by name.
enum Family : long { PLANAR_2R = 1, PLANAR_3R = 2, UR = 3, SPHERICAL_WRIST = 4,
                     RRP_SPHERICAL_WRIST = 5, WRIST_2_3_PARALLEL = 6,
                     WRIST_1_2_INTERSECTING = 7, THREE_PARALLEL = 8, SCARA = 9,
                     CYLINDRICAL = 10, CARTESIAN = 11, BASE_WRIST_4_5_PARALLEL = 12,
                     BASE_WRIST_5_6_INTERSECTING = 13, WRIST_GENERAL = 14 };
struct FamilyRow {
  const char* name;
  long code, joints, sources;
};
constexpr long TABLES = from(OWN_TABLE) | from(REBUILT_TABLE);
constexpr FamilyRow FAMILY_TABLE[] = {
    {"planar_2r", PLANAR_2R, 2, TABLES},
    {"planar_3r", PLANAR_3R, 3, TABLES},
    {"ur", UR, 6, TABLES},
    {"spherical_wrist", SPHERICAL_WRIST, 6, TABLES},
    {"rrp_spherical_wrist", RRP_SPHERICAL_WRIST, 6, TABLES},
    {"wrist_2_3_parallel", WRIST_2_3_PARALLEL, 6, from(AXES)},
    {"wrist_1_2_intersecting", WRIST_1_2_INTERSECTING, 6, from(AXES) | from(REBUILT_TABLE)},
    {"three_parallel", THREE_PARALLEL, 6, from(AXES)},
    {"scara", SCARA, 4, from(AXES)},
    {"cylindrical", CYLINDRICAL, 3, from(AXES)},
    {"cartesian", CARTESIAN, 3, from(AXES)},
    {"base_wrist_4_5_parallel", BASE_WRIST_4_5_PARALLEL, 6, from(AXES) | from(REVERSED_TABLE)},
    {"base_wrist_5_6_intersecting", BASE_WRIST_5_6_INTERSECTING, 6,
     from(AXES) | from(REVERSED_TABLE)},
    {"wrist_general", WRIST_GENERAL, 6, from(AXES)},
};
constexpr long FAMILY_COUNT = sizeof(FAMILY_TABLE) / sizeof(FAMILY_TABLE[0]);
constexpr bool codes_are_rows() {   // row k - 1 has code k: family_joints indexes by code
  for (long i = 0; i < FAMILY_COUNT; ++i)
    if (FAMILY_TABLE[i].code != i + 1) return false;
  return true;
}
static_assert(codes_are_rows(), "FAMILY_TABLE: the codes are 1..FAMILY_COUNT in order");

// A plan's kernel: its family and the source it solves from (FAMILY_TABLE's).
struct Kernel {
  long family, source;
};

// The joints family `kind` solves, or -1 for an unknown code.
inline long family_joints(long kind) {
  return kind >= 1 && kind <= FAMILY_COUNT ? FAMILY_TABLE[kind - 1].joints : -1;
}

// Whether family `kind` solves from `source` (false for an unknown code or source).
inline bool solves_from(long kind, long source) {
  return family_joints(kind) > 0 && source >= 0 && source < SOURCE_COUNT &&
         (FAMILY_TABLE[kind - 1].sources & (1L << source)) != 0;
}


// t wrapped into [-pi, pi) (t itself where it is already, as most of atan2's are).
template <class V> DHK_INLINE V wrap_angle(V t) {
  auto inside = (-M_PI <= t) & (t < M_PI);
  return trig::sel(inside, t, t - TWO_PI * floor_of((t + M_PI) / TWO_PI));
}

// Rows 0..k-1 of the candidate table Q (k, n) as joint values: less each joint's offset
// (theta's for a revolute joint, d's for a prismatic one; none when !dh, the values being
// joint values already), revolute ones wrapped as wrap_angle does. Each joint's column, four
// rows at a time, the lanes as wrap_angle's formula.
DHK_CLONES inline void joint_values_of(double* Q, long k, const Model& M, bool dh) {
  using namespace trig;
  long n = M.n;
  for (long i = 0; i < n; ++i) {
    bool prismatic = M.prismatic(i);
    double off = dh ? param(M, i, prismatic ? 3 : 4) : 0.0;
    for (long b = 0; b < k; b += 4) {
      V4 t = lanes(Q + i, b, k, 0.0, n) - off;
      put_lanes(Q + i, b, k, prismatic ? t : wrap_angle(t), n);
    }
  }
}

// The law of cosines of two_link: (c2, s2 >= 0) of the elbow down theta_2; false where
// (x, y) is out of reach.
inline bool elbow(double x, double y, double a1, double a2, double& c2, double& s2) {
  c2 = (x * x + y * y - a1 * a1 - a2 * a2) / (2 * a1 * a2);
  if (!(-1 - ROUND_OFF <= c2 && c2 <= 1 + ROUND_OFF)) return false;
  c2 = std::min(1.0, std::max(-1.0, c2));
  s2 = std::sqrt(1 - c2 * c2);
  return true;
}

// two_link's three atan2 arguments (Y[0..2], X[0..2]: the direction to the point, theta_2
// elbow down, the lean of link 2), the angles' (cos, sin) into cs if given; returns the
// number of solutions (0-2).
inline long two_link_args(double x, double y, double a1, double a2, double* Y, double* X,
                          CS cs[2][2] = nullptr) {
  double c2, s2;
  if (!elbow(x, y, a1, a2, c2, s2)) return 0;
  Y[0] = y; X[0] = x;
  Y[1] = s2; X[1] = c2;
  Y[2] = a2 * s2; X[2] = a1 + a2 * c2;
  if (cs) {                                   // the angles' (cos, sin), from the same sides
    double r = trig::norm2(x, y), u = a1 + a2 * c2, v = a2 * s2, rho = trig::norm2(u, v);
    double cp = r > 0 ? x / r : 1.0, sp = r > 0 ? y / r : 0.0;
    double cl = rho > 0 ? u / rho : 1.0, sl = rho > 0 ? v / rho : 0.0;
    cs[0][0] = {cp * cl + sp * sl, sp * cl - cp * sl};
    cs[0][1] = {c2, s2};
    cs[1][0] = {cp * cl - sp * sl, sp * cl + cp * sl};
    cs[1][1] = {c2, -s2};
  }
  return s2 == 0.0 ? 1 : 2;                   // fully stretched or folded: one solution
}


// (theta_1, theta_2) rows of out (2 x 2) with a1 (c1, s1) + a2 (c12, s12) = (x, y): Spong
// Example 3.1 (law of cosines, elbow down and up). Returns the number of rows (0-2).
inline long two_link(double x, double y, double a1, double a2, double out[2][2]) {
  double Y[3], X[3], g[3];
  long k = two_link_args(x, y, a1, a2, Y, X);
  if (k == 0) return 0;
  trig::atan2_n(Y, X, g, 3);
  two_link_rows(g, out);
  return k;
}

inline long planar(const Model& M, const double* T, bool three, Table Th) {
  double a1 = param(M, 0, 0), a2 = param(M, 1, 0);
  double x = T[3], y = T[7];
  double phi = std::atan2(T[4], T[0]);
  if (three) {
    double a3 = param(M, 2, 0);
    x = x - a3 * std::cos(phi);
    y = y - a3 * std::sin(phi);
  }
  double tt[2][2];
  long k = two_link(x, y, a1, a2, tt);
  for (long i = 0; i < k; ++i) {
    Th(i, 0) = tt[i][0];
    Th(i, 1) = tt[i][1];
    if (three) Th(i, 2) = phi - tt[i][0] - tt[i][1];
  }
  return k;
}

// ur() for the other arms with axes 2, 3, 4 parallel and axes 5 and 6 meeting (a_5 = 0):
// twists alpha_1, alpha_4, alpha_5 of any angle, offsets a_4, d_2, d_3. The wrist point o_5
// is D = d_2 + d_3 + d_4 + d_5 cos alpha_4 from the arm plane through o_1, normal z_1 =
// (s1 sin alpha_1, -c1 sin alpha_1, cos alpha_1) (theta_1). z_1 . z_6 = cos
// alpha_4 cos alpha_5 - sin alpha_4 sin alpha_5 cos theta_5 (theta_5, both signs); z_1 in
// frame 6 is R_z(-theta_6) w, w = R_x(-alpha_5) R_z(-theta_5) R_x(-alpha_4) z (theta_6, for
// each theta_5); the end of link 3 is o_4 - a_4 x_4 (- d_4 z_3, out of the plane).
inline long ur_general(const Model& M, const double* T, double theta6_free, Table Th,
                       const double* last) {
  double a2 = param(M, 1, 0), a3 = param(M, 2, 0), a4 = param(M, 3, 0), d6 = param(M, 5, 3);
  double a1 = param(M, 0, 0), ca1 = param(M, 0, 1), sa1 = param(M, 0, 2), d1 = param(M, 0, 3);
  double c4a = param(M, 3, 1), s4a = param(M, 3, 2), c5a = param(M, 4, 1), s5a = param(M, 4, 2);
  double D = param(M, 1, 3) + param(M, 2, 3) + param(M, 3, 3) + param(M, 4, 3) * c4a;
  double cos_p = c4a * c5a - s4a * s5a, cos_m = c4a * c5a + s4a * s5a;   // cos(a4 +- a5)
  double px = T[3] - d6 * T[2], py = T[7] - d6 * T[6], pz = T[11] - d6 * T[10];
  double off = (D - ca1 * (pz - d1)) / sa1;             // s1 px - c1 py
  double r = trig::norm2(px, py);
  if (r < std::fabs(off) - ROUND_OFF || r < EPS) return 0;
  CosSin<double> t1cs[2];
  shoulder_pair(px, py, r, off, t1cs);
  // atan2 arguments: theta_1 (0, 1); per branch j = 2 theta_1 + sign of theta_5, at 2 + 6 j:
  // theta_5, theta_6, theta_234, then two_link's three
  double Y[28], X[28], ang[28];
  std::fill(Y, Y + 28, 1.0);
  std::fill(X, X + 28, 1.0);
  long rows[4] = {0, 0, 0, 0};
  bool free6[4] = {false, false, false, false};
  for (int a = 0; a < 2; ++a) {
    double c1 = t1cs[a].c, s1 = t1cs[a].s;
    Y[a] = s1; X[a] = c1;
    double z1[3] = {s1 * sa1, -c1 * sa1, ca1};          // z_6 . z_1, x_6 . z_1, y_6 . z_1
    double zz = T[2] * z1[0] + T[6] * z1[1] + T[10] * z1[2];
    double xz = T[0] * z1[0] + T[4] * z1[1] + T[8] * z1[2];
    double yz = T[1] * z1[0] + T[5] * z1[1] + T[9] * z1[2];
    double c5 = (c4a * c5a - zz) / (s4a * s5a);
    if (std::fabs(c5) > 1 + ROUND_OFF) continue;
    c5 = std::max(-1.0, std::min(1.0, c5));
    // sin theta_5 from (1 -+ c5) (s4a s5a)^2 = (cos(a4 + a5) - zz)(zz - cos(a4 - a5)), each
    // factor as (1 -+ cos) -+ (1 -+ zz) with the small ones, 1 -+ zz = (xz^2 + yz^2) / (1 +-
    // zz): its digits kept where axis 6 comes along +-z_1
    double su2 = xz * xz + yz * yz, big = zz > 0.0 ? 1.0 + zz : 1.0 - zz, small = su2 / big;
    double om = zz > 0.0 ? small : big, op = zz > 0.0 ? big : small;     // 1 - zz, 1 + zz
    double f1 = cos_p > 0.0 ? (cos_p - 1.0) + om : (1.0 + cos_p) - op;
    double f2 = cos_m > 0.0 ? (1.0 - cos_m) - om : op - (1.0 + cos_m);
    double s5 = std::sqrt(std::max(0.0, f1 * f2)) / std::fabs(s4a * s5a);
    double x1[3] = {c1, s1, 0.0}, y1[3] = {-s1 * ca1, c1 * ca1, sa1};
    double o1[3] = {a1 * c1, a1 * s1, d1};
    for (int b = 0; b < 2; ++b) {
      if (b == 1 && s5 == 0.0) break;                   // one theta_5
      int j = 2 * a + b;
      double sb = b == 0 ? s5 : -s5, *y = Y + 2 + 6 * j, *x = X + 2 + 6 * j;
      y[0] = sb; x[0] = c5;
      double wx = s4a * sb, wy = c5a * s4a * c5 + s5a * c4a, hw = trig::norm2(wx, wy);
      CS c6;
      free6[j] = hw < SINGULAR_SIN;                            // z_1 along z_6: theta_6 free
      if (free6[j]) {
        trig::sincos(theta6_free, c6.s, c6.c);
      } else {
        double cy = wy * xz - wx * yz, cx = wx * xz + wy * yz, h = trig::norm2(cx, cy);
        y[1] = cy; x[1] = cx;
        c6 = {cx / h, cy / h};
      }
      double m0, m4, PX, PY;
      ur_plane(M, T, c5, sb, c6.c, c6.s, last, x1, y1, o1, a4, m0, m4, PX, PY);
      y[2] = m4; x[2] = m0;
      rows[j] = two_link_args(PX, PY, a2, a3, y + 3, x + 3);
    }
  }
  trig::atan2_n(Y, X, ang, 28);
  long k = 0;
  for (int j = 0; j < 4; ++j) {
    const double* g = ang + 2 + 6 * j;                // theta_5, theta_6, theta_234, two_link's
    double tt[2][2];
    if (rows[j] == 0) continue;
    two_link_rows(g + 3, tt);
    for (long i = 0; i < rows[j]; ++i) {
      Th(k, 0) = ang[j / 2]; Th(k, 1) = tt[i][0]; Th(k, 2) = tt[i][1];
      Th(k, 3) = g[2] - tt[i][0] - tt[i][1]; Th(k, 4) = g[0];
      Th(k, 5) = free6[j] ? theta6_free : g[1];
      k += 1;
    }
  }
  return k;
}

// The three atan2 arguments (Y, X) of the ZYZ angles (eq. 2.29-2.38) of R_6^3 = R_3^0^T
// R_6^0 (phi = 0 where |(r13, r23)| < ZYZ_SINGULAR), as euler_zyz_from_matrix forms them.
inline void zyz_args(const double* R, double* Y, double* X) {
  double r13 = R[2], r23 = R[5], h = trig::norm2(r13, r23);
  bool singular = h < ZYZ_SINGULAR;
  double cf = singular ? 1.0 : r13 / h, sf = singular ? 0.0 : r23 / h;
  Y[0] = singular ? 0.0 : r23; X[0] = singular ? 1.0 : r13;
  Y[1] = std::fabs(cf * r13 + sf * r23); X[1] = R[8];
  Y[2] = cf * R[3] - sf * R[0]; X[2] = cf * R[4] - sf * R[1];
}

// P^T B of 3 x 3 blocks (P's rows sp apart, B's sb apart: 3 for a rotation, 4 for a
// transform's) into out (3 x 3).
inline void transpose_product(const double* P, long sp, const double* B, long sb, double* out) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      out[3 * r + c] = P[r] * B[c] + P[sp + r] * B[sb + c] + P[2 * sp + r] * B[2 * sb + c];
}

inline void wrist_args(const double* T, CMat R03, double* Y, double* X) {
  double R[9];
  transpose_product(R03.p, R03.s, T, 4, R);                   // R_6^3 = R_3^0^T R_6^0
  zyz_args(R, Y, X);
}

// Rows k, k + 1 of Th: theta_4..6 from the ZYZ angles g of R_6^3 = R_{z,theta4}
// R_{y,-s theta5} R_{z,theta6} (s = sin alpha_4); both branches (theta_5, theta_4 + pi,
// theta_6 + pi). At the wrist singularity theta_4 = theta4_free.
inline void wrist_rows(const Model& M, const double* g, double theta4_free, Table Th, long k) {
  double f = g[0], th = g[1], p = g[2];
  if (th < SINGULAR_SIN) {
    p = p + f - theta4_free;
    f = theta4_free;
  }
  double s4a = param(M, 3, 2);
  Th(k, 3) = f; Th(k, 4) = -s4a * th; Th(k, 5) = p;
  Th(k + 1, 3) = f + M_PI; Th(k + 1, 4) = s4a * th; Th(k + 1, 5) = p + M_PI;
}

// Rows k.. of Th for one arm solution (theta_1..3 in t) with its wrist: the ZYZ angles g
// (wrist_rows: both branches) where z is null, else the general wrist's rows z on queue A.
// Returns their number.
DHK_INLINE long arm_rows(const Model& M, Table Th, long k, const double* t, const double* g,
                         double theta4_free, const ZyzRows* z, const Atan2Queue* A) {
  int rows = z ? z->m : 2;
  for (int r = 0; r < rows; ++r)
    for (int i = 0; i < 3; ++i) Th(k + r, i) = t[i];
  if (!z) {
    wrist_rows(M, g, theta4_free, Th, k);
    return 2;
  }
  for (int r = 0; r < rows; ++r) {
    Th(k + r, 3) = z->a[r].of(*A); Th(k + r, 4) = z->b[r].of(*A); Th(k + r, 5) = z->c[r].of(*A);
  }
  return rows;
}

inline void wrist(const Model& M, const double* T, CMat R03, double theta4_free, Table Th,
                  long k) {
  double Y[3], X[3], g[3];
  wrist_args(T, R03, Y, X);
  trig::atan2_n(Y, X, g, 3);
  wrist_rows(M, g, theta4_free, Th, k);
}

// T_3^0 (into out) of the arm angles in row k of Th (joint 3 prismatic or revolute).
inline void T03(const Model& M, Table Th, long k, double* out) {
  double A[16], B[16], C[16], q[3];
  for (long i = 0; i < 3; ++i)
    q[i] = Th(k, i) - (M.prismatic(i) ? param(M, i, 3) : param(M, i, 4));
  dh_matrix(q[0], M.row(0), false, A);
  dh_matrix(q[1], M.row(1), false, B);
  affine_product(A, B, C);
  dh_matrix(q[2], M.row(2), false, A);
  affine_product(C, A, out);
}

// Whether a spherical wrist's twists are the ZYZ pattern (alpha_4 = +-90 deg, alpha_5 =
// -alpha_4), held exactly by the model (Robot rounds twists within 1e-12 of 90 deg).
inline bool zyz_wrist(const Model& M) {
  return param(M, 3, 1) == 0.0 && param(M, 4, 1) == 0.0 && param(M, 4, 2) == -param(M, 3, 2);
}

// A spherical wrist whose twists are not the ZYZ pattern (alpha_4 = +-90 deg, alpha_5 =
// -alpha_4): in frame 3, R_6^3 = R_z(theta4) R_x(alpha4) R_z(theta5) R_x(alpha5) R_z(theta6)
// = rot(h_a, theta4) rot(h_b, theta5) rot(h_c, theta6) R_x(alpha4 + alpha5) with h_a = z,
// h_b = R_x(alpha4) z, h_c = R_x(alpha4) R_x(alpha5) z: the geometric kernels' general wrist
// (general_wrist_defer) on those axes, its constants kept per thread for the last twists.
// From R_6^3, its L = B_l^T W B_r has column 3 B_l^T R_6^3 z and column 1 B_l^T R_6^3 x_r,
// x_r = R_x(alpha4 + alpha5)^T x_c.
struct DhWrist {
  double key[4] = {NAN, NAN, NAN, NAN};                 // cos, sin of alpha_4, alpha_5
  Chain axes;
  Vec x_r;
  double c45, inv_s45;                                  // cos a4 cos a5, 1 / (sin a4 sin a5)
  bool mirrored;                                        // alpha_5 = -alpha_4 exactly
};

inline const DhWrist& dh_wrist(const Model& M) {
  thread_local DhWrist w;
  double c4 = param(M, 3, 1), s4 = param(M, 3, 2), c5 = param(M, 4, 1), s5 = param(M, 4, 2);
  if (w.key[0] == c4 && w.key[1] == s4 && w.key[2] == c5 && w.key[3] == s5) return w;
  Chain& C = w.axes;
  C.n = 6;
  for (int i = 3; i < 6; ++i) C.prismatic[i] = false;
  C.h[3] = {0.0, 0.0, 1.0};
  C.h[4] = {0.0, -s4, c4};
  C.h[5] = {0.0, -(c4 * s5 + s4 * c5), c4 * c5 - s4 * s5};
  prepare_general_wrist(C);
  const Vec& x = C.wb[0];                                 // R_x(-alpha5) R_x(-alpha4) x
  Vec y = {x[0], c4 * x[1] + s4 * x[2], -s4 * x[1] + c4 * x[2]};
  w.x_r = {y[0], c5 * y[1] + s5 * y[2], -s5 * y[1] + c5 * y[2]};
  w.c45 = c4 * c5;
  w.inv_s45 = 1.0 / (s4 * s5);
  w.mirrored = c5 == c4 && s5 == -s4;
  w.key[0] = c4; w.key[1] = s4; w.key[2] = c5; w.key[3] = s5;
  return w;
}

// The general wrist away from its singular directions (|(r13, r23)|^2 > 0.1): from R_6^3's
// third column and row alone, as Spong's ZYZ angles (eq. 2.27-2.38) are. R_6^3 e_3 =
// R_z(theta4) a and e_3^T R_6^3 = b^T R_z(theta6) with a = R_x(a4) R_z(theta5) R_x(a5) e_3 =
// (s5 S, -c4 s5 C - s4 c5, c4 c5 - s4 s5 C) and b = (s4 S, s4 c5 C + c4 s5, a_z) (C, S: cos,
// sin theta5), so r33 gives C (both signs of S), and theta4 = atan2(r23, r13) - atan2(a_y,
// a_x), theta6 = atan2(b_y, b_x) - atan2(r32, r31); S -> -S mirrors a_x and b_x, so both
// solutions take the same five atan2s. With alpha_5 = -alpha_4, b = (-a_x, a_y): four, since
// atan2(b_y, b_x) = pi - atan2(a_y, a_x). False where the wrist is near singular, for
// general_wrist_defer, whose theta6 takes up theta4's error there.
// (far_wrist_rows: its rows from the five (mirrored: four) slots from t5 on: theta5, then
// theta4's two and theta6's two (one) angles.)
inline int far_wrist_slots(bool mirrored) { return mirrored ? 4 : 5; }
inline void far_wrist_rows(long t5, double S, bool mirrored, ZyzRows& z) {
  long p4 = t5 + 1, x4 = t5 + 2, p6 = t5 + 3, x6 = t5 + 4;
  z.a[0] = lazy(p4, x4, 1.0, -1.0);                    // S > 0
  z.b[0] = lazy(t5);
  z.a[1] = lazy(p4, x4, 1.0, 1.0, -M_PI);              // -S: atan2(y, -x) = pi - atan2(y, x)
  z.b[1] = lazy(t5, -1, -1.0);
  if (mirrored) {                                      // atan2(b_y, b_x) = pi - x4
    z.c[0] = lazy(x4, p6, -1.0, -1.0, M_PI);
    z.c[1] = lazy(x4, p6, 1.0, -1.0);
  } else {
    z.c[0] = lazy(x6, p6, 1.0, -1.0);
    z.c[1] = lazy(x6, p6, -1.0, -1.0, M_PI);
  }
  z.m = S > 0.0 ? 2 : 1;
}

inline bool dh_general_wrist_far(const DhWrist& w, const double* R, Atan2Queue& A,
                                 ZyzRows& z) {
  double su2 = R[2] * R[2] + R[5] * R[5];
  if (!(su2 > FAR_WRIST)) return false;
  double c4 = w.key[0], s4 = w.key[1], c5 = w.key[2], s5 = w.key[3];
  double C = (w.c45 - R[8]) * w.inv_s45;
  z.m = 0;
  if (!cosine(C)) return true;                          // out of the wrist's reach
  double S = std::sqrt((1.0 - C) * (1.0 + C));
  long t5 = A.add(S, C);
  A.add(R[5], R[2]);
  A.add(-c4 * s5 * C - s4 * c5, s5 * S);
  A.add(R[7], R[6]);
  if (!w.mirrored) A.add(s4 * c5 * C + c4 * s5, s4 * S);
  far_wrist_rows(t5, S, w.mirrored, z);
  return true;
}

// general_wrist_defer's L of R_6^3 (3 x 3, full).
inline void dh_wrist_matrix(const DhWrist& w, const double* R, double* L) {
  const Vec* l = w.axes.wl;
  double z[3] = {R[2], R[5], R[8]}, x[3];
  for (int r = 0; r < 3; ++r) x[r] = R[3 * r] * w.x_r[0] + R[3 * r + 1] * w.x_r[1] +
                                     R[3 * r + 2] * w.x_r[2];
  for (int i = 0; i < 3; ++i) {
    L[3 * i + 2] = l[i][0] * z[0] + l[i][1] * z[1] + l[i][2] * z[2];
    L[3 * i] = l[i][0] * x[0] + l[i][1] * x[1] + l[i][2] * x[2];
    L[3 * i + 1] = NAN;
  }
}

// The general wrist of R_6^3: dh_general_wrist_far, else (near its singular directions)
// general_wrist_defer.
DHK_INLINE void dh_general_wrist(const DhWrist& w, const double* R, double free_a,
                                 Atan2Queue& A, ZyzRows& z) {
  if (dh_general_wrist_far(w, R, A, z)) return;
  double L[9];
  dh_wrist_matrix(w, R, L);
  general_wrist_defer(w.axes, L, free_a, A, z);
}

// PUMA- and industrial-type arm: wrist centre -> theta_1, then a 2R problem in frame 1. The
// wrist centre p (relative to o_0 + d_1 z_0) has p . z_1 = d_2 + d_3 (the lateral offset,
// which o_1 does not change), giving theta_1; in frame 1, whose origin is a_1 along x_1 (the
// shoulder offset of KUKA / ABB / Fanuc arms), X = p . x_1 - a_1 and Y = p . y_1 are reached by
// links a_2 and |(a_3, d_4)|; R_6^3 gives the wrist.
//
// spherical_wrist's candidates of the lanes' end frames T[t] (tool and flange removed) into
// Th[t], their numbers into k[t]; theta1_free[t], theta4_free[t]: theta_1 with the wrist
// centre on axis 1, theta_4 at the wrist singularity. Written once for one target (V = double)
// and four (V = trig::V4, the batch). The general wrist (not ZYZ): away from its singular
// directions in closed form with the lanes (dh_general_wrist_far), near them (rare)
// general_wrist_defer on the lane alone.
template <class V>
DHK_INLINE void spherical_wrist_kernel(const Model& M, const double* const T[],
                                       const double* theta1_free, const double* theta4_free,
                                       Table* Th, long* k) {
  using trig::abs_of;
  using trig::max_of;
  using trig::min_of;
  using trig::sel;
  using Mask = MaskOf<V>;
  constexpr int L = Lanes<V>::n;
  bool general = !zyz_wrist(M);
  const DhWrist* gw = general ? &dh_wrist(M) : nullptr;
  int per = general ? far_wrist_slots(gw->mirrored) : 0, wrist_slots = 4 * per;
  double a1 = param(M, 0, 0), d1 = param(M, 0, 3), a2 = param(M, 1, 0), a3 = param(M, 2, 0);
  double d4 = param(M, 3, 3), d6 = param(M, 5, 3);
  double c1a = param(M, 0, 1), s1a = param(M, 0, 2), c3a = param(M, 2, 1), s3a = param(M, 2, 2);
  V px = element<V>(T, 3) - d6 * element<V>(T, 2), py = element<V>(T, 7) - d6 * element<V>(T, 6);
  V pz = element<V>(T, 11) - d6 * element<V>(T, 10) - d1;
  V off = (trig::splat<V>(param(M, 1, 3) + param(M, 2, 3) + d4 * c3a) - c1a * pz) / s1a;
  V r = norm2_of(px, py);
  Mask out = r < abs_of(off) - ROUND_OFF;                       // spherical_wrist's first return 0
  Mask free1 = r < EPS;
  out = out | (free1 & (abs_of(off) > EPS));
  CosSin<V> t1[2];
  {
    shoulder_pair(px, py, r, off, t1);
    for (int t = 0; t < L; ++t) {
      if (!lane(free1, t)) continue;
      double fs, fc;
      trig::sincos(theta1_free[t], fs, fc);
      for (int a = 0; a < 2; ++a) {
        at(t1[a].c, t) = fc;
        at(t1[a].s, t) = fs;
      }
    }
  }
  double Lk = trig::norm2(a3, s3a * d4);
  CS b{a3 / Lk, s3a * d4 / Lk};
  thread_local double beta_y = NAN, beta_x = NAN, beta = 0.0;    // as spherical_wrist's
  if (s3a * d4 != beta_y || a3 != beta_x) {
    beta_y = s3a * d4;
    beta_x = a3;
    beta = trig::atan2(beta_y, beta_x);
  }
  // spherical_wrist's 20 atan2 slots, each four lanes (unused: 1.0, any in-domain pair); with
  // the general wrist its 8 arm slots and then five (or four) per arm solution
  // (dh_general_wrist_far)
  V Y[28], X[28];
  double ang[28 * L];
  for (int j = 0; j < 28; ++j) Y[j] = X[j] = trig::splat<V>(1.0);
  Mask far[4], reach_w[4];                                   // per arm solution 2 a + i
  V S_w[4], R_w[4][9];
  V one = trig::splat<V>(1.0), zero = trig::splat<V>(0.0);
  Mask rows[2][2];                                           // arm solution i of theta_1 a
  for (int a = 0; a < 2; ++a) {
    CosSin<V> c1 = t1[a];
    Y[a] = sel(out, one, c1.s); X[a] = sel(out, one, c1.c);     // (out: never read)
    V PX = px * c1.c + py * c1.s - a1;
    V PY = c1a * (py * c1.c - px * c1.s) + s1a * pz;
    // two_link_args(PX, PY, a2, L): elbow's law of cosines, then the three angles' sides
    V c2 = (PX * PX + PY * PY - a2 * a2 - Lk * Lk) / (2 * a2 * Lk);
    Mask reach = (-1 - ROUND_OFF <= c2) & (c2 <= 1 + ROUND_OFF);
    c2 = min_of(one, max_of(trig::splat<V>(-1.0), c2));
    V s2 = sqrt_of(1 - c2 * c2);
    V* Ya = Y + 2 + 3 * a;
    V* Xa = X + 2 + 3 * a;
    Ya[0] = sel(reach, PY, one); Xa[0] = sel(reach, PX, one);
    Ya[1] = sel(reach, s2, one); Xa[1] = sel(reach, c2, one);
    Ya[2] = sel(reach, Lk * s2, one); Xa[2] = sel(reach, a2 + Lk * c2, one);
    V rr = norm2_of(PX, PY), u = a2 + Lk * c2, v = Lk * s2, rho = norm2_of(u, v);
    V cp = sel(rr > 0, PX / rr, one), sp = sel(rr > 0, PY / rr, zero);
    V cl = sel(rho > 0, u / rho, one), sl = sel(rho > 0, v / rho, zero);
    CosSin<V> e[2][2] = {{{cp * cl + sp * sl, sp * cl - cp * sl}, {c2, s2}},
                   {{cp * cl - sp * sl, sp * cl + cp * sl}, {c2, -s2}}};
    rows[a][0] = reach & not_of(out);
    rows[a][1] = reach & not_of(out) & (s2 != 0.0);
    if (a == 1) {
      rows[1][0] = rows[1][0] & not_of(free1);
      rows[1][1] = rows[1][1] & not_of(free1);
    }
    // W = R_1^0^T R_6^0 (dh_matrix_cs, transpose_product)
    const double* row0 = M.row(0);
    double ca = row0[1], sa = row0[2];
    V A[9] = {c1.c, -c1.s * ca, c1.s * sa, c1.s, c1.c * ca, -c1.c * sa, zero, trig::splat<V>(sa),
               trig::splat<V>(ca)};
    V W[9];
    for (int rr_ = 0; rr_ < 3; ++rr_)
      for (int cc = 0; cc < 3; ++cc)
        W[3 * rr_ + cc] = A[rr_] * element<V>(T, cc) + A[3 + rr_] * element<V>(T, 4 + cc) +
                          A[6 + rr_] * element<V>(T, 8 + cc);
    const double* row3 = M.row(2);
    double ca3 = row3[1], sa3 = row3[2];
    for (int i = 0; i < 2; ++i) {
      CosSin<V> g = e[i][0];
      CosSin<V> h{b.c * e[i][1].c - b.s * e[i][1].s, b.s * e[i][1].c + b.c * e[i][1].s};
      // R_6^3 = (R_3^1)^T W of the elbow angles (g, h): the family has alpha_2 = 0, which the
      // model holds as exactly (1, 0) (Robot rounds twists within 1e-12 of a multiple of 90
      // deg), so R_3^1 = R_{z,theta2+theta3} R_{x,alpha3} and R_6^3 = R_{x,alpha3}^T
      // (R_{z,theta23}^T W), of which rows 1 and 2 and r33 are formed (all of it for the
      // general wrist)
      V c = g.c * h.c - g.s * h.s, s = g.s * h.c + g.c * h.s, R[9], U1[3];
      for (int j = 0; j < 3; ++j) {
        R[j] = c * W[j] + s * W[3 + j];
        U1[j] = c * W[3 + j] - s * W[j];
        R[3 + j] = ca3 * U1[j] + sa3 * W[6 + j];
      }
      Mask use = rows[a][i];
      if (general) {                                       // elbow_wrist_rotation's full R
        for (int j = 0; j < 2; ++j) R[6 + j] = ca3 * W[6 + j] - sa3 * U1[j];
        R[8] = ca3 * W[8] - sa3 * U1[2];
        int w = 2 * a + i;
        for (int j = 0; j < 9; ++j) R_w[w][j] = R[j];
        // dh_general_wrist_far
        double c4 = gw->key[0], s4 = gw->key[1], c5 = gw->key[2], s5 = gw->key[3];
        V su2 = R[2] * R[2] + R[5] * R[5], C = (gw->c45 - R[8]) * gw->inv_s45;
        far[w] = su2 > FAR_WRIST;
        reach_w[w] = (C <= 1.0 + EPS) & (C >= -1.0 - EPS);      // cosine()
        C = min_of(one, max_of(trig::splat<V>(-1.0), C));
        V S = sqrt_of((1.0 - C) * (1.0 + C));
        S_w[w] = S;
        Mask fill = use & far[w] & reach_w[w];
        V y[5] = {S, R[5], -c4 * s5 * C - s4 * c5, R[7], s4 * c5 * C + c4 * s5};
        V x[5] = {C, R[2], s5 * S, R[6], s4 * S};
        for (int j = 0; j < per; ++j) {
          Y[8 + per * w + j] = sel(fill, y[j], one);
          X[8 + per * w + j] = sel(fill, x[j], one);
        }
        continue;
      }
      R[8] = ca3 * W[8] - sa3 * U1[2];
      // zyz_args
      V r13 = R[2], r23 = R[5], hh = norm2_of(r13, r23);
      Mask singular = hh < ZYZ_SINGULAR;
      V cf = sel(singular, one, r13 / hh), sf = sel(singular, zero, r23 / hh);
      V* Yw = Y + 8 + 3 * (2 * a + i);
      V* Xw = X + 8 + 3 * (2 * a + i);
      Yw[0] = sel(use, sel(singular, zero, r23), one);
      Xw[0] = sel(use, sel(singular, one, r13), one);
      Yw[1] = sel(use, abs_of(cf * r13 + sf * r23), one);
      Xw[1] = sel(use, R[8], one);
      Yw[2] = sel(use, cf * R[3] - sf * R[0], one);
      Xw[2] = sel(use, cf * R[4] - sf * R[1], one);
    }
  }
  trig::atan2_n(reinterpret_cast<const double*>(Y), reinterpret_cast<const double*>(X), ang,
                general ? L * (8 + wrist_slots) : 20 * L);
  for (int t = 0; t < L; ++t) {
    Table& Tt = Th[t];
    long kt = 0;
    // the general wrist's rows (ZyzRows) on a queue of the lane's own: its five slots per arm
    // solution, then general_wrist_defer's where the wrist is near its singular directions
    Atan2Queue Aq;
    ZyzRows zw[4];
    if (general) {
      bool near = false;
      for (int w = 0; w < 4; ++w) near |= lane(rows[w / 2][w % 2], t) && !lane(far[w], t);
      Aq.m = wrist_slots;
      for (int j = 0; j < wrist_slots; ++j) Aq.ang[j] = ang[L * (8 + j) + t];
      if (near)                            // Aq.run() below takes them all again
        for (int j = 0; j < wrist_slots; ++j) {
          Aq.Y[j] = at(Y[8 + j], t);
          Aq.X[j] = at(X[8 + j], t);
        }
      for (int w = 0; w < 4; ++w) {
        zw[w].m = 0;
        if (!lane(rows[w / 2][w % 2], t)) continue;
        if (!lane(far[w], t)) {
          double R[9], L[9];
          for (int j = 0; j < 9; ++j) R[j] = at(R_w[w][j], t);
          dh_wrist_matrix(*gw, R, L);
          general_wrist_defer(gw->axes, L, theta4_free[t], Aq, zw[w]);
        } else if (lane(reach_w[w], t)) {
          far_wrist_rows(per * w, at(S_w[w], t), gw->mirrored, zw[w]);
        }
      }
      if (near) Aq.run();                  // atan2 of the same arguments: the same angles
    }
    for (int a = 0; a < 2; ++a) {
      double g[3] = {ang[L * (2 + 3 * a) + t], ang[L * (3 + 3 * a) + t],
                     ang[L * (4 + 3 * a) + t]}, tt[2][2];
      two_link_rows(g, tt);
      for (int i = 0; i < 2; ++i) {
        if (!lane(rows[a][i], t)) continue;
        double arm[3] = {ang[L * a + t], tt[i][0], tt[i][1] + beta};
        int w = 8 + 3 * (2 * a + i);
        double zyz[3] = {ang[L * w + t], ang[L * (w + 1) + t], ang[L * (w + 2) + t]};
        kt += arm_rows(M, Tt, kt, arm, zyz, theta4_free[t],
                       general ? &zw[2 * a + i] : nullptr, &Aq);
      }
    }
    k[t] = kt;
  }
}

// One target's candidates into Th; returns their number.
inline long spherical_wrist(const Model& M, const double* T, double theta1_free,
                            double theta4_free, Table Th) {
  const double* ends[1] = {T};
  long k;
  spherical_wrist_kernel<double>(M, ends, &theta1_free, &theta4_free, &Th, &k);
  return k;
}

// R <- R_z(theta)^T R and R_x(alpha)^T R (3 x 3, row-major; (c, s) of the angle): the
// frame-by-frame product R_3^0^T R_6^0 of shoulder_wrist.
DHK_INLINE void turn_back_z(double c, double s, double* R) {
  for (int j = 0; j < 3; ++j) {
    double r0 = R[j], r1 = R[3 + j];
    R[j] = c * r0 + s * r1;
    R[3 + j] = c * r1 - s * r0;
  }
}
DHK_INLINE void turn_back_x(double c, double s, double* R) {
  for (int j = 0; j < 3; ++j) {
    double r1 = R[3 + j], r2 = R[6 + j];
    R[3 + j] = c * r1 + s * r2;
    R[6 + j] = c * r2 - s * r1;
  }
}

// shoulder_wrist's constants of links 2..4, kept per thread for the last table: v, theta_3's
// equation (K_0, 1 / |(K_c, K_s)|; 0 where the centre or the shoulder point lies on axis 3)
// and the angle of (K_c, K_s) with its (cos, sin).
struct ShoulderLinks {
  double key[9] = {NAN};
  double vx, vy, vz, K0, inv_R, phi, cphi, sphi;
};

inline const ShoulderLinks& shoulder_links(const Model& M) {
  thread_local ShoulderLinks k;
  double key[9] = {param(M, 1, 0), param(M, 1, 1), param(M, 1, 2), param(M, 1, 3),
                   param(M, 2, 0), param(M, 2, 1), param(M, 2, 2), param(M, 2, 3),
                   param(M, 3, 3)};
  if (std::equal(key, key + 9, k.key)) return k;
  std::copy(key, key + 9, k.key);
  double a2 = key[0], c2a = key[1], s2a = key[2], d2 = key[3];
  double a3 = key[4], c3a = key[5], s3a = key[6], d3 = key[7], d4 = key[8];
  k.vx = a3;
  k.vy = -s3a * d4;
  k.vz = d3 + c3a * d4;
  double wx = a2, wy = s2a * d2, wz = c2a * d2;
  double Kc = 2.0 * (wx * k.vx + wy * k.vy), Ks = 2.0 * (wy * k.vx - wx * k.vy);
  k.K0 = a2 * a2 + d2 * d2 + k.vx * k.vx + k.vy * k.vy + k.vz * k.vz + 2.0 * wz * k.vz;
  double R = trig::norm2(Kc, Ks);
  k.inv_R = R < ROUND_OFF ? 0.0 : 1.0 / R;
  k.cphi = R > 0 ? Kc / R : 1.0;
  k.sphi = R > 0 ? Ks / R : 0.0;
  k.phi = trig::atan2(Ks, Kc);
  return k;
}

// Axes 1 and 2 meeting (a_1 = 0, alpha_1 not 0 or 180 deg) and a spherical wrist, any other
// offsets and twists of links 2 and 3 (a Stanford-type arm with a revolute joint 3). With P
// the wrist centre less the shoulder point (0, 0, d_1), P = R_{z,theta1} (R_{x,alpha1}
// R_{z,theta2} q), q = w_0 + R_{x,alpha2} R_{z,theta3} v, w_0 = (a_2, 0, d_2) and v = (a_3,
// -d_4 sin alpha_3, d_3 + d_4 cos alpha_3) (eq. 3.10). |P| = |q| gives K_c c3 + K_s s3 = |P|^2
// - K_0 with w = R_{x,alpha2}^T w_0 (theta_3, both); P's z, sin alpha_1 (s2 q_x + c2 q_y) +
// cos alpha_1 q_z = P_z, gives theta_2 (both); then theta_1 turns (n_x, n_y), n = R_{x,alpha1}
// R_{z,theta2} q, onto (P_x, P_y). The wrist as spherical_wrist's, on R_6^3 = R_3^0^T R_6^0
// formed link by link. Free angles: theta_1 with the centre on axis 1, theta_2 on axis 2.
inline long shoulder_wrist(const Model& M, const double* T, const double* free, Table Th) {
  double d1 = param(M, 0, 3), c1a = param(M, 0, 1), s1a = param(M, 0, 2);
  double a2 = param(M, 1, 0), c2a = param(M, 1, 1), s2a = param(M, 1, 2), d2 = param(M, 1, 3);
  double c3a = param(M, 2, 1), s3a = param(M, 2, 2), d6 = param(M, 5, 3);
  const ShoulderLinks& K = shoulder_links(M);
  double px = T[3] - d6 * T[2], py = T[7] - d6 * T[6], pz = T[11] - d6 * T[10] - d1;
  double vx = K.vx, vy = K.vy, vz = K.vz;
  if (K.inv_R == 0.0) return 0;             // the wrist centre or the shoulder on axis 3
  double c = (px * px + py * py + pz * pz - K.K0) * K.inv_R;
  if (!cosine(c)) return 0;
  Atan2Queue A;
  Lazy t3[2];
  CS c3[2];
  int n3 = pair_about(known(K.phi), K.cphi, K.sphi, c, A, t3, c3);
  bool general = !zyz_wrist(M);
  const DhWrist* gw = general ? &dh_wrist(M) : nullptr;
  struct Arm {
    Lazy t[3];
    long wrist;                                // the ZYZ angles' first slot
  } arms[4];
  ZyzRows zw[4];
  int m = 0;
  double r2 = px * px + py * py, inv_r2 = 1.0 / r2;
  bool on_axis1 = r2 < EPS * EPS, far_from_axis1 = r2 > 1e-4 * (r2 + pz * pz);
  for (int b = 0; b < n3; ++b) {
    CS f = c3[b];
    double ux = f.c * vx - f.s * vy, uy = f.s * vx + f.c * vy;
    double qx = a2 + ux, qy = c2a * uy - s2a * vz, qz = d2 + s2a * uy + c2a * vz;
    double e = (pz - c1a * qz) / s1a, rho2 = qx * qx + qy * qy;   // s2 q_x + c2 q_y = e
    Lazy t2[2];
    CS c2[2];
    int n2;
    if (rho2 < EPS * EPS) {                    // the wrist centre on axis 2: theta_2 free
      if (std::fabs(e) > EPS) continue;
      t2[0] = known(free[1]);
      c2[0] = cs_of(free[1]);
      n2 = 1;
    } else {
      double rho = std::sqrt(rho2), c = e / rho;
      if (!cosine(c)) continue;
      n2 = pair_defer_r(qx, qy, rho, c, A, t2, c2);
    }
    for (int a = 0; a < n2; ++a) {
      CS g = c2[a];
      double nx = g.c * qx - g.s * qy, ny = c1a * (g.s * qx + g.c * qy) - s1a * qz;
      Arm& arm = arms[m];
      CS h;
      if (on_axis1) {
        arm.t[0] = known(free[0]);
        h = cs_of(free[0]);
      } else {
        // |(x, y)| = |n_xy| r, |n_xy| = r but for n's rounding (about 1e-16 |q|): 1 / r^2
        // and a Newton step for 1 / |n_xy| (1 / r off by that) unless that rounding is a
        // sizeable part of r (the centre near axis 1, its theta_1 ill-conditioned)
        double y = nx * py - ny * px, x = nx * px + ny * py;
        double inv = far_from_axis1 ? inv_r2 * (1.5 - 0.5 * (nx * nx + ny * ny) * inv_r2)
                                    : 1.0 / trig::norm2(x, y);
        arm.t[0] = lazy(A.add(y, x));
        h = {x * inv, y * inv};
      }
      arm.t[1] = t2[a];
      arm.t[2] = t3[b];
      double R[9] = {T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]};
      turn_back_z(h.c, h.s, R);
      turn_back_x(c1a, s1a, R);
      turn_back_z(g.c, g.s, R);
      turn_back_x(c2a, s2a, R);
      turn_back_z(f.c, f.s, R);
      turn_back_x(c3a, s3a, R);                 // R_6^3
      if (general) {
        dh_general_wrist(*gw, R, free[3], A, zw[m]);
      } else {
        double Y[3], X[3];
        zyz_args(R, Y, X);
        arm.wrist = A.add(Y[0], X[0]);
        A.add(Y[1], X[1]);
        A.add(Y[2], X[2]);
      }
      ++m;
    }
  }
  A.run();
  long k = 0;
  for (int j = 0; j < m; ++j) {
    const Arm& arm = arms[j];
    double t[3] = {arm.t[0].of(A), arm.t[1].of(A), arm.t[2].of(A)};
    k += arm_rows(M, Th, k, t, general ? nullptr : A.ang + arm.wrist, free[3],
                  general ? &zw[j] : nullptr, &A);
  }
  return k;
}

// Stanford-type arm (R R P, a_1..3 = 0, alpha_1, alpha_2 = +-90, alpha_3 = 0). With sigma_i =
// sin alpha_i, z_1 = (sigma_1 s1, -sigma_1 c1, 0) and z_2 = (sigma_2 s2 c1, sigma_2 s2 s1,
// -sigma_1 sigma_2 c2), the wrist centre is o_c = o_1 + d_2 z_1 + D z_2 with D = d_3 + d_4
// (Spong sec. 3.3.2, spherical configuration). In frame 0 its (x, y) is R_{z,theta1} (u,
// -sigma_1 d_2) with u = sigma_2 D s2 = +-sqrt(r^2 - d_2^2), giving theta_1; D c2 = -sigma_1
// sigma_2 (z_c - d_1) and D = +-|(u, D c2)| give theta_2 and d_3. Up to 4 arm solutions x 2
// wrist branches.
inline long rrp_spherical_wrist(const Model& M, const double* T, double theta4_free, Table Th) {
  double d1 = param(M, 0, 3), d2 = param(M, 1, 3), d4 = param(M, 3, 3), d6 = param(M, 5, 3);
  double s1a = param(M, 0, 2), s2a = param(M, 1, 2);
  double px = T[3] - d6 * T[2], py = T[7] - d6 * T[6], pz = T[11] - d6 * T[10];
  double r2 = px * px + py * py;
  if (r2 < d2 * d2 - ROUND_OFF) return 0;
  double u0 = std::sqrt(std::max(0.0, r2 - d2 * d2));
  double v = -s1a * s2a * (pz - d1);                       // D c2
  double phi = std::atan2(py, px);
  double R[16];
  long k = 0;
  for (int b = 0; b < 2; ++b) {
    if (b == 1 && u0 == 0.0) break;                         // o_c over the z_0 axis
    double u = b == 0 ? u0 : -u0;
    double t1 = phi - std::atan2(-s1a * d2, u);
    double D0 = trig::norm2(u, v);
    if (D0 < EPS) continue;
    for (double D : {D0, -D0}) {
      double t2 = std::atan2(s2a * u / D, v / D);
      Th(k, 0) = t1; Th(k, 1) = t2; Th(k, 2) = D - d4;
      Th(k + 1, 0) = t1; Th(k + 1, 1) = t2; Th(k + 1, 2) = D - d4;
      T03(M, Th, k, R);
      wrist(M, T, m4(R), theta4_free, Th, k);
      k += 2;
    }
  }
  return k;
}

// The end frame E (4 x 4) of q, as fk_into's last frame but with the sines and cosines of
// trig::sincos_n (within 1 ulp of libm's, all joints at once): the batch's FK check of the
// answer it returns. The three rows of the running product T_i^0 are the lanes of its four
// columns, each link multiplied in by link_step, which link_product_cs applies row by row
// (so the same bits).
DHK_CLONES inline void fk_check_end(const double* q, const Model& M, double* E) {
  using namespace trig;
  double theta[MAX_AXES] = {}, d[MAX_AXES], st[MAX_AXES], ct[MAX_AXES];
  for (long i = 0; i < M.n; ++i) link_variables(q[i], M.row(i), theta[i], d[i]);
  sincos_n(theta, st, ct, M.n);
  V4 c0 = {1.0, 0.0, 0.0, 0.0}, c1 = {0.0, 1.0, 0.0, 0.0}, c2 = {0.0, 0.0, 1.0, 0.0}, c3 = {};
  for (long i = 0; i < M.n; ++i)
    link_step(c0, c1, c2, c3, ct[i], st[i], d[i], M.row(i), M.modified);
  double F[16];
  for (int r = 0; r < 3; ++r) {
    F[4 * r] = c0[r];
    F[4 * r + 1] = c1[r];
    F[4 * r + 2] = c2[r];
    F[4 * r + 3] = c3[r];
  }
  F[12] = 0.0; F[13] = 0.0; F[14] = 0.0; F[15] = 1.0;
  if (M.has_tool)
    affine_product(F, M.T_tool, E);
  else
    std::memcpy(E, F, sizeof F);
}

// (|e_p|, |e_o|) of the pose E against Tt, as pose_error_into's (its angle by trig::atan2).
inline void check_errors(const double* E, const double* Tt, double& ep, double& eo) {
  double s, c;
  error_parts(E, Tt, ep, s, c);
  eo = std::fabs(trig::atan2(s, c));
}

// Raw closed-form joint vectors into Q (MAX_SOLUTIONS, n) of the end pose T_0_end (tool
// removed here); returns their number, or -1 for an unknown code. Revolute values are wrapped
// into [-pi, pi); not yet checked, may repeat at singularities. M.n >= family_joints(kind).
// Candidates of a geometric family, optionally with joint `free` held at `v` (the family then
// describes the other n - 1 joints: a 7-DOF arm's free joint, as IKFast's and EAIK's).
inline long geometric_candidates(long kind, const Model& M, const double* T_0_end,
                                 const double* seed, double* Q, long free = -1, double v = 0.0) {
  if (M.n > MAX_AXES - 1) return 0;          // the chain arrays' size (families have <= 7)
  const Chain& C = cached_chain(M, free, v);
  Motion G = motion_of(C, T_0_end);
  long n = M.n, nr = C.n;
  double s[MAX_AXES], R[MAX_SOLUTIONS * MAX_AXES];
  for (long i = 0, j = 0; i < n; ++i)
    if (i != free) s[j++] = seed[i];
  double* out = free >= 0 ? R : Q;
  long k;
  if (kind == BASE_WRIST_4_5_PARALLEL || kind == BASE_WRIST_5_6_INTERSECTING) {
    const Chain& Cr = cached_chain(M, free, v, true);
    Motion Gr = reversed_motion(G);
    double sr[MAX_AXES];
    for (long i = 0; i < nr; ++i) sr[i] = -s[nr - 1 - i];
    k = kind == BASE_WRIST_4_5_PARALLEL ? wrist_2_3_parallel(Cr, Gr, sr, out)
                                        : wrist_1_2_intersecting(Cr, Gr, sr, out);
    for (long row = 0; row < k; ++row) {
      double* x = out + row * nr;
      std::reverse(x, x + nr);
      for (long i = 0; i < nr; ++i) x[i] = -x[i];
    }
  } else {
  switch (kind) {
    case WRIST_2_3_PARALLEL: k = wrist_2_3_parallel(C, G, s, out); break;
    case WRIST_1_2_INTERSECTING: k = wrist_1_2_intersecting(C, G, s, out); break;
    case WRIST_GENERAL: k = wrist_general(C, G, s, out); break;
    case THREE_PARALLEL: k = three_parallel(C, G, s, out); break;
    case SCARA: k = scara(C, G, s, out); break;
    case CYLINDRICAL: k = cylindrical(C, G, s, out); break;
    case CARTESIAN: k = cartesian(C, G, out); break;
    default: return -1;
  }
  }
  if (free >= 0)
    for (long row = 0; row < k; ++row)
      for (long i = 0, j = 0; i < n; ++i) Q[row * n + i] = i == free ? v : R[row * nr + j++];
  joint_values_of(Q, k, M, false);
  return k;
}

// A 6R table's last link with a fixed part (standard DH, a_6 != 0 or alpha_6 != 0): the
// kernels solve the table with a_6 = alpha_6 = 0, A_6's fixed part Trans_{x,a_6}
// Rot_{x,alpha_6} (eq. 3.10) then belonging to the tool, T_6^0 = T_{6'}^0 Trans_{x,a_6}
// Rot_{x,alpha_6}: for a target T_0_end they solve T_0_end (Trans_x Rot_x T_tool)^-1. Only
// the UR kernel reads A_6 itself (its row, `last`, then that of a_6 = alpha_6 = 0). Tables
// that write the flange as alpha_6 = 180 deg (the KUKA KR5's) are then the same arm.
struct Flange {
  double last[ROW_SIZE];
  bool folded;
  Flange(const Model& M, bool six) {
    const double* row = M.row(M.n - 1);
    folded = six && !M.modified && (row[0] != 0.0 || row[1] != 1.0 || row[2] != 0.0);
    std::copy(row, row + ROW_SIZE, last);
    if (!folded) return;
    last[0] = 0.0;
    last[1] = 1.0;
    last[2] = 0.0;
  }
};

// The end frame the DH-table kernels solve for, into T: T_0_end less the tool and the flange.
inline void kernel_end(const Model& M, const Flange& F, const double* T_0_end, double* T) {
  if (!F.folded && !M.has_tool) {
    std::copy(T_0_end, T_0_end + 16, T);
    return;
  }
  double E[16], inv[16];
  if (F.folded) {
    const double* row = M.row(M.n - 1);
    double X[16] = {1, 0, 0, row[0], 0, row[1], -row[2], 0, 0, row[2], row[1], 0, 0, 0, 0, 1};
    if (M.has_tool)
      affine_product(X, M.T_tool, E);
    else
      std::copy(X, X + 16, E);
  } else {
    std::copy(M.T_tool, M.T_tool + 16, E);
  }
  invert_transform(m4(E), w4(inv));
  affine_product(T_0_end, inv, T);
}

// Whether a UR-family table has the UR table's own twists and offsets (ur(); the others of
// the family take ur_general()).
inline bool ur_exact(const Model& M) {
  return param(M, 0, 1) == 0.0 && param(M, 0, 2) == 1.0 && param(M, 3, 1) == 0.0 &&
         param(M, 3, 2) == 1.0 && param(M, 4, 1) == 0.0 && param(M, 4, 2) == -1.0 &&
         param(M, 3, 0) == 0.0 && param(M, 1, 3) == 0.0 && param(M, 2, 3) == 0.0;
}

// candidates() of a DH-table kernel (a family solving from a table) on M's table.
inline long dh_candidates(long kind, const Model& M, const double* T_0_end, const double* seed,
                          double* Q) {
  long n = M.n;
  bool six = kind == UR || kind == SPHERICAL_WRIST || kind == RRP_SPHERICAL_WRIST ||
             kind == WRIST_1_2_INTERSECTING || kind == BASE_WRIST_5_6_INTERSECTING ||
             kind == BASE_WRIST_4_5_PARALLEL;
  Flange F(M, six);
  double T[16];
  kernel_end(M, F, T_0_end, T);
  Table Th{Q, n};
  long k;
  switch (kind) {
    case PLANAR_2R: case PLANAR_3R: k = planar(M, T, kind == PLANAR_3R, Th); break;
    case UR: {
      double t6 = seed[5] + param(M, 5, 4);
      k = ur_exact(M) ? ur(M, T, t6, Th, F.last) : ur_general(M, T, t6, Th, F.last);
      break;
    }
    case SPHERICAL_WRIST: case BASE_WRIST_4_5_PARALLEL:
      k = spherical_wrist(M, T, seed[0] + param(M, 0, 4), seed[3] + param(M, 3, 4), Th);
      break;
    case WRIST_1_2_INTERSECTING: case BASE_WRIST_5_6_INTERSECTING: {
      double free[4];
      for (int i = 0; i < 4; ++i) free[i] = seed[i] + param(M, i, 4);
      k = shoulder_wrist(M, T, free, Th);
      break;
    }
    case RRP_SPHERICAL_WRIST: k = rrp_spherical_wrist(M, T, seed[3] + param(M, 3, 4), Th); break;
    default: return -1;
  }
  joint_values_of(Q, k, M, true);
  return k;
}

// A rebuilt table's (M.canon) end frame T for T_0_end (in its frame 0, less its tool; with
// `reversed`, of T_0_end^-1) and its variables' seed, s_i seed_i (reversed: s_i
// (-seed_{n+1-i})).
inline void canonical_input(const Model& M, bool reversed, const double* T_0_end,
                            const double* seed, double* T, double* seed_c) {
  long n = M.n;
  const double* s = canonical_signs(M);
  double B[16], inv[16];
  for (long i = 0; i < n; ++i) seed_c[i] = s[i] * (reversed ? -seed[n - 1 - i] : seed[i]);
  const double* end = T_0_end;
  if (reversed) {
    invert_transform(m4(T_0_end), w4(inv));
    end = inv;
  }
  affine_product(canonical_base_inverse(M), end, B);
  affine_product(B, canonical_tool_inverse(M), T);
}

// The k rows of Q, the rebuilt table's joint values, as the robot's: q_i = s_i theta_i
// (reversed: joint i from the table's n + 1 - i, negated).
inline void canonical_output(const Model& M, bool reversed, double* Q, long k) {
  long n = M.n;
  const double* s = canonical_signs(M);
  for (long c = 0; c < k; ++c) {
    double* row = Q + c * n;
    for (long i = 0; i < n; ++i) row[i] *= s[i];
    if (reversed)
      for (long i = 0, j = n - 1; i <= j; ++i, --j) {
        double t = row[i];
        row[i] = -row[j];
        row[j] = -t;
      }
  }
}

// The kernel's raw joint vectors (see geometric_candidates), or -1 where it does not solve
// from that source (a table source needs no free joint; a rebuilt one, the pack's table).
inline long candidates(Kernel K, const Model& M, const double* T_0_end, const double* seed,
                       double* Q, long free = -1, double v = 0.0) {
  long n = M.n;
  // the kernels write every row they return, up to their family's joints (a library
  // memset per target otherwise)
  if (n > family_joints(K.family))
    for (long i = 0; i < MAX_SOLUTIONS * n; ++i) Q[i] = 0.0;
  if (!solves_from(K.family, K.source)) return -1;
  if (K.source == AXES) return geometric_candidates(K.family, M, T_0_end, seed, Q, free, v);
  if (free >= 0) return -1;
  if (K.source == OWN_TABLE) return dh_candidates(K.family, M, T_0_end, seed, Q);
  if (!M.canon) return -1;
  // the rebuilt table (dh_kinematics.ik.canonical): its end frame (T_0_end in its frame 0,
  // less its tool), its variables s_i q_i, the seed's too
  bool reversed = K.source == REVERSED_TABLE;
  double seed_c[MAX_AXES] = {}, T[16];
  canonical_input(M, reversed, T_0_end, seed, T, seed_c);
  long k = dh_candidates(K.family, canonical_model(M), T, seed_c, Q);
  canonical_output(M, reversed, Q, k);
  return k;
}

// The answer among m ordered solutions: the first within the limits, else the first (m > 0).
inline long answer_of(const bool* inside, long m) {
  long i = 0;
  while (i < m && !inside[i]) ++i;
  return i < m ? i : 0;
}

// Every distinct closed-form solution meeting the tolerances, best first, into out (k, n),
// ep, eo, inside (k each; room for MAX_SOLUTIONS). Each revolute joint is shifted by 2 pi into
// the limits nearest the seed (or, when no shift fits, just nearest the seed), then checked
// with FK (fk_check_end: the batch's check, so both report the same errors). Order: distance
// to the seed, or the normalized margin to the nearest limit (largest first) when
// farthest_from_limits. Returns the number of solutions, or -1 (candidates()'s).
// With answer_only, |e_o| is computed only for the answer (answer_of), NaN for the others:
// the atan2 of each check is mostly not needed.
inline long solutions(Kernel K, const Model& M, const double* T_0_end, const double* seed,
                      const double* lo, const double* hi, double tol_p, double tol_o,
                      bool position_only, bool farthest_from_limits, double* out, double* ep,
                      double* eo, bool* inside, long free = -1, double v = 0.0,
                      bool answer_only = false) {
  long n = M.n;                          // <= MAX_AXES - 1 (family_joints, plus one held)
  double Q[MAX_SOLUTIONS * MAX_AXES];
  long k = candidates(K, M, T_0_end, seed, Q, free, v);
  if (k < 0) return -1;
  bool shifted[MAX_SOLUTIONS];
  shift_rows_into_limits(Q, k, seed, lo, hi, M, shifted);
  double score[MAX_SOLUTIONS], rs[MAX_SOLUTIONS], rc[MAX_SOLUTIONS];   // rotation (sin, cos)
  long m = 0;
  for (long c = 0; c < k; ++c) {
    const double* q = Q + c * n;
    bool ins = shifted[c];
    double e_p, e_s, e_c, E[16];
    fk_check_end(q, M, E);                        // the batch's check (best_solution)
    error_parts(E, T_0_end, e_p, e_s, e_c);
    if (!(e_p <= tol_p && (position_only || within_angle(e_s, e_c, tol_o)))) continue;
    bool dup = false;                             // within SAME_SOLUTION of one kept
    for (long t = 0; t < m && !dup; ++t) {
      long i = 0;
      while (i < n && std::fabs(out[t * n + i] - q[i]) <= SAME_SOLUTION) ++i;
      dup = i == n;
    }
    if (dup) continue;
    double sc = solution_score(q, seed, lo, hi, n, farthest_from_limits);
    long j = m;                                   // insertion into the ordered list
    while (j > 0 && score[j - 1] > sc) {
      for (long i = 0; i < n; ++i) out[j * n + i] = out[(j - 1) * n + i];
      ep[j] = ep[j - 1]; rs[j] = rs[j - 1]; rc[j] = rc[j - 1]; score[j] = score[j - 1];
      inside[j] = inside[j - 1];
      j -= 1;
    }
    for (long i = 0; i < n; ++i) out[j * n + i] = q[i];
    ep[j] = e_p; rs[j] = e_s; rc[j] = e_c; score[j] = sc; inside[j] = ins;
    m += 1;
  }
  long answer = m > 0 ? answer_of(inside, m) : 0;
  for (long j = 0; j < m; ++j)
    eo[j] = !answer_only || j == answer ? std::fabs(std::atan2(rs[j], rc[j])) : NAN;
  return m;
}

// The first of solutions()'s answers within the limits (closest to the seed), into q_out,
// and its errors; false (errors inf) if there is none. Cheaper: candidates are shifted and
// scored first, then checked with FK in that order, and the first that passes is the answer
// (batches need only that one).
// (best_of_candidates: the same for the k candidates Q of T_0_end, candidates()'s.)
inline bool best_of_candidates(double* Q, long k, const Model& M, const double* T_0_end,
                               const double* seed, const double* lo, const double* hi,
                               double tol_p, double tol_o, bool position_only, double* q_out,
                               double& ep, double& eo) {
  long n = M.n;
  double score[MAX_SOLUTIONS];
  bool inside[MAX_SOLUTIONS];
  shift_rows_into_limits(Q, k, seed, lo, hi, M, inside);
  auto answer = [&](long c) {            // candidate c, if it passes its FK check
    const double* q = Q + n * c;
    double E[16];
    fk_check_end(q, M, E);
    check_errors(E, T_0_end, ep, eo);
    if (!(ep <= tol_p && (position_only || eo <= tol_o))) return false;
    for (long i = 0; i < n; ++i) q_out[i] = q[i];
    return true;
  };
  // the closest first, without sorting: it is almost always the answer (the first of the
  // order below; among equal scores the first candidate, as a stable sort)
  long best = -1;
  double best_score = INF;                // score[best], kept apart for a branch-free loop
  for (long c = 0; c < k; ++c) {
    double sc = score[c] = solution_score(Q + n * c, seed, lo, hi, n, false);
    bool better = inside[c] && sc < best_score;
    best = better ? c : best;
    best_score = trig::sel(better, sc, best_score);
  }
  if (best >= 0 && answer(best)) return true;
  // it failed its check: the others within the limits, closest first
  long order[MAX_SOLUTIONS], m = 0;
  for (long c = 0; c < k; ++c) {
    if (!inside[c] || c == best) continue;
    long j = m++;
    for (; j > 0 && score[order[j - 1]] > score[c]; --j) order[j] = order[j - 1];
    order[j] = c;
  }
  for (long j = 0; j < m; ++j)
    if (answer(order[j])) return true;
  ep = eo = INF;
  return false;
}

inline bool best_solution(Kernel K, const Model& M, const double* T_0_end, const double* seed,
                          const double* lo, const double* hi, double tol_p, double tol_o,
                          bool position_only, double* q_out, double& ep, double& eo) {
  double Q[MAX_SOLUTIONS * MAX_AXES];
  long k = candidates(K, M, T_0_end, seed, Q);
  return best_of_candidates(Q, k, M, T_0_end, seed, lo, hi, tol_p, tol_o, position_only, q_out,
                            ep, eo);
}

}  // namespace dhk
