"""Shared test helpers: seeded random joints and rotations, sign-aware quaternion comparison."""

import numpy as np


def random_q(robot, rng, n):
    """Return n joint vectors (n, robot.n) uniform within the limits, clipped to +-2 pi."""
    lo = np.maximum(robot.lower, -2 * np.pi)
    hi = np.minimum(robot.upper, 2 * np.pi)
    return rng.uniform(lo, hi, size=(n, robot.n))


def random_quaternions(rng, n):
    """Return n uniformly distributed unit quaternions (x, y, z, w), shape (n, 4)."""
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1)[:, None]


def random_rotations(rng, n):
    """Return n uniformly distributed rotation matrices, shape (n, 3, 3), built without our code.

    Rodrigues' formula written out independently: R = I + sin t K + (1 - cos t) K^2.
    """
    k = rng.normal(size=(n, 3))
    k /= np.linalg.norm(k, axis=1)[:, None]
    t = rng.uniform(0.0, np.pi, size=n)
    K = np.zeros((n, 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    return np.eye(3) + np.sin(t)[:, None, None] * K + (1 - np.cos(t))[:, None, None] * (K @ K)


def random_transforms(rng, n, scale=2.0):
    """Return n random homogeneous transforms, shape (n, 4, 4)."""
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = random_rotations(rng, n)
    T[:, :3, 3] = rng.uniform(-scale, scale, size=(n, 3))
    T[:, 3, 3] = 1.0
    return T


def assert_same_rotation_quaternion(q1, q2, atol=1e-12):
    """Assert that q1 and q2, shape (..., 4), are the same rotation (q and -q are equal)."""
    q1, q2 = np.asarray(q1), np.asarray(q2)
    d = np.minimum(np.abs(q1 - q2).max(axis=-1), np.abs(q1 + q2).max(axis=-1))
    assert d.max(initial=0.0) <= atol, f'quaternions differ by {d.max():.3g}'


def rot(axis, t):
    """Return the basic rotation written out by hand from the book (eq. 2.2, 2.6, 2.7)."""
    c, s = np.cos(t), np.sin(t)
    return {
        'x': np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        'y': np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        'z': np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def twist_by_differences(robot, q, qd, h=1e-6):
    """Return the end frame's twist (v, w) (6,) for joint velocities qd at q, without J.

    Central differences of FK along q + t qd: v from the position, w from R_dot R^T = [w]
    (base frame, at the end frame's origin).
    """
    from dh_kinematics import kinematics as kin
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    Ta, Tb = kin.end_pose(robot, q - h * qd), kin.end_pose(robot, q + h * qd)
    v = (Tb[:3, 3] - Ta[:3, 3]) / (2 * h)
    S = (Tb[:3, :3] - Ta[:3, :3]) / (2 * h) @ kin.end_pose(robot, q)[:3, :3].T
    return np.concatenate([v, [S[2, 1], S[0, 2], S[1, 0]]])


def same_joints(a, b, tol=1e-6):
    """Whether joint vectors a and b are within tol in every joint, angles modulo 2 pi."""
    return float(np.abs(np.angle(np.exp(1j * (np.asarray(a) - b)))).max()) < tol


def multistart_solutions(robot, T, rng, starts=300):
    """Return the distinct in-limit solutions of T a dense multi-start search finds.

    The numerical solver from ``starts`` random configurations (within the limits, clipped to
    +-pi), to 1e-12; each answer shifted by 2 pi into the limits; the oracle for the closed
    forms' solution sets of arms near a family.
    """
    from dh_kinematics.kernels import ik as _k
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    options = _k.LMOptions(robot.lower, robot.upper, np.ones(robot.n), 1e-12, 1e-12, False,
                           200)
    Q, _, _, ok = _k.lm_batch(rng.uniform(lo, hi, (starts, robot.n)), robot.kernel_pack,
                              np.repeat(T[None], starts, 0), options, 0, 1, False)
    found = []
    for q in Q[ok]:
        s, inside = _k.shift_into_limits(q[None], q.copy(), robot.lower, robot.upper,
                                         robot.kernel_pack)
        if inside[0] and not any(same_joints(s[0], f) for f in found):
            found.append(s[0])
    return found
