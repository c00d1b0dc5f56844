"""Every IK solution of a general 6R arm (no special structure): Raghavan and Roth's method.

For any six revolute joints, up to 16 solutions, from an eigenvalue problem (Raghavan & Roth
1993, in Manocha & Canny's numerical form, 1994):

1. A_3 A_4 A_5 = A_2^-1 A_1^-1 T_6^0 A_6^-1 (Spong eq. 3.10 for every A_i). The third and
   fourth columns of both sides, l and p, do not depend on theta_6; l, p, p.p, l.p, p x l and
   (p.p) l - 2 (l.p) p are 14 equations P(theta_3) x_45 = Q x_12, where x_45 are the 9
   products of (sin, cos, 1) of theta_4 and theta_5, x_12 the 8 of theta_1 and theta_2 (plus a
   constant), and P is linear in (1, sin theta_3, cos theta_3). P and Q are not derived by
   hand: both sides are evaluated on a 3 x 3 grid of angles, where the monomials are
   independent, and solved for (exact: the structure is an identity).
2. The 6 combinations of the 14 that Q annihilates leave 6 equations in theta_3..5 alone;
   with x = tan(theta / 2) they are quadratic in x_4 and x_5; multiplied by x_4 as well, 12
   equations in the 12 monomials x_4^i x_5^j (i <= 3, j <= 2): Sigma(x_3) m = 0 with Sigma
   quadratic in x_3. det Sigma(x_3) = 0 is a 24 x 24 eigenvalue problem (its companion form).
3. Each real x_3 gives theta_4 and theta_5 from its eigenvector, theta_1 and theta_2 from
   Q x_12 = P x_45, theta_6 from A_6 = (A_1 ... A_5)^-1 T_6^0; a few Gauss-Newton steps on
   the pose error (with the Jacobian) remove the eigen solver's rounding; FK checks each.

Random but fixed offsets of theta_3, theta_4 and theta_5 keep x = tan(theta / 2) finite at
the solutions (theta = pi otherwise has no x). Numerical limits: see :func:`general_6r_q`.
"""

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from .numeric import seed_vector
from .pose_error import pose_error
from .result import DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_POSITION_TOLERANCE, IKResult, \
    IKStatus
from .route import structure
from .. import kinematics as kin
from ..kernels import chain as _chain, ik as _k
from ..robot import Robot
from ..transforms.homogeneous import invert_transform
from ..transforms.validation import check_transform

# offsets of theta_3, theta_4, theta_5 (radians), any values: a solution at theta_3 = pi +
# offset makes the leading matrix singular, and the next triple is used
_OFFSETS = ((0.4142, -0.7321, 1.1892), (-1.3127, 0.9053, -0.3519), (2.2361, 1.7321, -2.6458))
_GRID = np.array([0.0, 0.5 * np.pi, np.pi])    # (sin, cos, 1) independent on these angles
#: a root's imaginary part, relative, below which it is taken as real
REAL_TOLERANCE = 1e-6


def _link(row, theta):
    """A_i of eq. 3.10 (standard DH) of one table row, for theta of any shape: (..., 4, 4)."""
    theta = np.asarray(theta, dtype=float)
    A = _chain.link_transforms(np.ascontiguousarray(theta.reshape(-1, 1)), row[None, :], False)
    return A.reshape(theta.shape + (4, 4))


def _fourteen(T):
    """Return the 14 equations' values of transforms' third and fourth columns (l, p)."""
    l, p = T[..., :3, 2], T[..., :3, 3]
    pp, lp = (p * p).sum(-1), (l * p).sum(-1)
    return np.concatenate([l, p, pp[..., None], lp[..., None], np.cross(p, l),
                           pp[..., None] * l - 2 * lp[..., None] * p], axis=-1)


_X = np.array([[np.sin(t), np.cos(t), 1.0] for t in _GRID])
#: the 9 monomials on the 3 x 3 grid (t's index major), and their inverse
_X9_INV = np.linalg.inv(np.einsum('ai,bj->abij', _X, _X).reshape(9, 9))


def _interpolate(values):
    """Return C (..., 14, 9) with f(t, u) = C @ kron((sin t, cos t, 1), (sin u, cos u, 1)).

    values (..., 3, 3, 14) are f on the grid (t, u in _GRID, t's index major).
    """
    return np.swapaxes(_X9_INV @ values.reshape(values.shape[:-3] + (9, 14)), -1, -2)


def standard_chain(robot: Robot):
    """Return (B, rows, theta offsets): T_6^0 = B A_1 ... A_6 with standard DH A_i.

    ``rows`` (6, 6) are the core's DH rows (``Robot.params``: a, cos alpha, sin alpha, d) with
    the theta offsets taken out (A_i then takes the DH angle). A modified (Craig) table is
    rewritten: its first link's a_0, alpha_0 become the fixed B, every other a_{i-1},
    alpha_{i-1} moves to row i - 1, the last row's a and alpha are 0.
    """
    P = robot.params.copy()
    P[:, 4] = 0.0
    theta = np.array([j.theta for j in robot.joints])
    if not robot.modified:
        return np.eye(4), P, theta
    a0, ca, sa = P[0, :3]
    B = np.array([[1.0, 0.0, 0.0, a0], [0.0, ca, -sa, 0.0], [0.0, sa, ca, 0.0],
                  [0.0, 0.0, 0.0, 1.0]])
    P[:-1, :3], P[-1, :3] = P[1:, :3].copy(), (0.0, 1.0, 0.0)
    return B, P, theta


def general_6r_q(robot: Robot, T_0_end: ArrayLike, newton_steps: int = 4) -> np.ndarray:
    """Return every joint vector q (k, 6), k <= 16, whose end pose is T_0_end (eq. 3.10).

    Candidates after the Newton steps, not yet checked against tolerances or limits (see
    :func:`solve_ik_general_6r`). Limits of the method: it needs Q of rank 8 and a regular
    24 x 24 problem (true of arms without special structure; arms of a closed-form family
    are refused, and so are arms with special structure of another kind, such as parallel
    axes beside an offset wrist, with ValueError), loses roots the eigen
    solver returns with an imaginary part above :data:`REAL_TOLERANCE` (a pair of real roots
    closer than about 1e-8 rad), and, near a singular configuration, may give two nearly
    equal candidates that the Newton steps join.
    """
    if robot.n != 6 or robot.is_prismatic.any():
        raise ValueError(f'general_6r: six revolute joints needed, {robot.name} has '
                         f'{robot.n} joints ({int(robot.is_prismatic.sum())} prismatic)')
    kind = structure(robot)
    if kind is not None:                 # special structure: the method degenerates there
        raise ValueError(f'general_6r: {robot.name} is a {kind} arm; its closed form '
                         '(solve_ik) gives every solution')
    T = np.asarray(T_0_end, dtype=float)
    B, rows, off = standard_chain(robot)
    tool = np.eye(4) if robot.T_n_tool is None else robot.T_n_tool
    T6 = invert_transform(B, check=False) @ T @ invert_transform(tool, check=False)
    A = [lambda t, i=i: _link(rows[i], t) for i in range(6)]
    right = T6 @ invert_transform(A[5](0.0), check=False)   # l and p do not depend on theta_6
    grid1, grid2 = np.meshgrid(_GRID, _GRID, indexing='ij')
    Q = _interpolate(_fourteen(invert_transform(A[1](grid2), check=False) @
                               invert_transform(A[0](grid1), check=False) @ right))
    Q8, q0 = Q[:, :8], Q[:, 8]
    U, sv, _ = np.linalg.svd(Q8)
    if sv[-1] < 1e-10 * sv[0]:
        raise ValueError('general_6r: the arm has special structure (the right side has rank '
                         f'{int((sv > 1e-10 * sv[0]).sum())} < 8); use its closed form')
    N = U[:, 8:].T                      # N Q8 = 0: 6 equations in theta_3..5 alone
    for offsets in _OFFSETS:
        q = _with_offsets(robot, T, T6, A, off, Q8, q0, N, offsets, newton_steps)
        if q is not None:
            return q
    raise ValueError('general_6r: the leading matrix is singular for every theta_3 offset tried: '
                     'special structure the method does not cover (parallel axes, say); the '
                     'numerical solver (solve_ik) finds its solutions one at a time')


def _with_offsets(robot, T, T6, A, off, Q8, q0, N, offsets, newton_steps):
    """Return the candidates with theta_3..5 = phi + offsets, or None if that is singular."""
    o3, o4, o5 = offsets
    # P(theta_3) = P1 + sin(phi) Ps + cos(phi) Pc, theta_3 = phi + o3; the constant of the
    # right side moved to the left
    g3, g4, g5 = np.meshgrid(_GRID, _GRID, _GRID, indexing='ij')
    P = _interpolate(_fourteen(A[2](g3 + o3) @ A[3](g4 + o4) @ A[4](g5 + o5)))   # (3, 14, 9)
    P1 = 0.5 * (P[0] + P[2])
    Pc, Ps = P[0] - P1, P[1] - P1
    P1 = P1.copy()
    P1[:, 8] -= q0
    # (sin, cos, 1) -> (1, x, x^2) / (1 + x^2) with x = tan(theta / 2)
    H1 = np.array([[0.0, 2.0, 0.0], [1.0, 0.0, -1.0], [1.0, 0.0, 1.0]])
    H = np.kron(H1, H1)                 # x_4^i x_5^j, i major
    G = [N @ M @ H for M in (P1, Ps, Pc)]

    def sigma(E):                       # (6, 9) -> (12, 12): the equations, and times x_4
        S = np.zeros((12, 12))
        E = E.reshape(6, 3, 3)
        for shift in (0, 1):
            for i in range(3):
                S[6 * shift:6 * shift + 6, 3 * (i + shift):3 * (i + shift) + 3] = E[:, i, :]
        return S
    S1, Ss, Sc = (sigma(E) for E in G)
    # (1 + x3^2) Sigma = x3^2 (S1 - Sc) + x3 (2 Ss) + (S1 + Sc)
    A2, A1, A0 = S1 - Sc, 2.0 * Ss, S1 + Sc
    probe = np.linalg.svd(A2 * 0.61**2 + A1 * 0.61 + A0, compute_uv=False)   # at x_3 = 0.61
    if probe[-1] < 1e-9 * probe[0]:       # det Sigma vanishes for every theta_3
        raise ValueError('general_6r: the arm has special structure (det Sigma(theta_3) '
                         'vanishes identically); use its closed form')
    lead_sv = np.linalg.svd(A2, compute_uv=False)
    if lead_sv[-1] < 1e-10 * lead_sv[0]:  # a root at x_3 = infinity: another offset
        return None
    lead = np.linalg.solve(A2, np.hstack([A0, A1]))
    C = np.zeros((24, 24))
    C[:12, 12:] = np.eye(12)
    C[12:, :12], C[12:, 12:] = -lead[:, :12], -lead[:, 12:]
    roots, vecs = np.linalg.eig(C)
    real = np.abs(roots.imag) <= REAL_TOLERANCE * (1.0 + np.abs(roots))
    if not real.any():
        return np.zeros((0, 6))
    x3 = roots[real].real
    m = vecs[:12, real].T.reshape(-1, 4, 3)            # per root: x_4^i x_5^j, up to scale
    m = (m / m.reshape(len(m), -1)[np.arange(len(m)), np.abs(m).reshape(len(m), -1)
                                   .argmax(axis=1)][:, None, None]).real
    # x_4 and x_5 as the least-squares ratios of neighbouring monomials
    x4 = (m[:, 1:, :] * m[:, :-1, :]).sum((1, 2)) / (m[:, :-1, :] ** 2).sum((1, 2))
    x5 = (m[:, :, 1:] * m[:, :, :-1]).sum((1, 2)) / (m[:, :, :-1] ** 2).sum((1, 2))
    phi, p4, p5 = 2.0 * np.arctan(x3), 2.0 * np.arctan(x4), 2.0 * np.arctan(x5)
    t3, t4, t5 = phi + o3, p4 + o4, p5 + o5
    x45 = np.einsum('ki,kj->kij', np.stack([np.sin(p4), np.cos(p4), np.ones_like(p4)], 1),
                    np.stack([np.sin(p5), np.cos(p5), np.ones_like(p5)], 1)).reshape(-1, 9)
    Pk = P1 + np.sin(phi)[:, None, None] * Ps + np.cos(phi)[:, None, None] * Pc
    rhs = np.einsum('kij,kj->ik', Pk, x45)                 # (14, k)
    x12 = np.linalg.lstsq(Q8, rhs, rcond=None)[0]          # (8, k): s1s2 s1c2 s1 c1s2 ...
    t1, t2 = np.arctan2(x12[2], x12[5]), np.arctan2(x12[6], x12[7])
    T05 = A[0](t1) @ A[1](t2) @ A[2](t3) @ A[3](t4) @ A[4](t5)
    R56 = invert_transform(T05, check=False) @ T6
    t6 = np.arctan2(R56[:, 1, 0], R56[:, 0, 0])
    q = np.stack([t1, t2, t3, t4, t5, t6], axis=1) - off
    return _newton(robot, q, T, newton_steps)


def _newton(robot, Q, T, steps):
    """Take a few Gauss-Newton steps on the pose error (the base-frame Jacobian), (k, 6)."""
    for _ in range(steps):
        e, ep, eo = pose_error(kin.end_pose(robot, Q), T)
        if (ep < 1e-14).all() and (eo < 1e-14).all():
            break
        Q = Q + np.einsum('kij,kj->ki', np.linalg.pinv(kin.jacobian(robot, Q)), e)
    return Q


def solve_ik_general_6r(robot: Robot, T_0_target: ArrayLike, seed: Optional[ArrayLike] = None,
                        position_tolerance: float = DEFAULT_POSITION_TOLERANCE,
                        orientation_tolerance: float = DEFAULT_ORIENTATION_TOLERANCE
                        ) -> IKResult:
    """Return every solution of a 6R arm's IK (:func:`general_6r_q`), as a closed form's.

    Each candidate is checked with FK against the tolerances, repeats (within 1e-9 rad after
    2 pi shifts) dropped, each shifted by 2 pi into the limits nearest the seed and ordered by
    distance to the seed, those within the limits first; ``q`` is the first within the
    limits. Status NO_SOLUTION (none meets the tolerances) or JOINT_LIMITS (none within the
    limits) otherwise. ValueError for an arm that is not 6R or has special structure.
    """
    T = check_transform(T_0_target, 'target')
    if T.shape != (4, 4):
        raise ValueError(f'target: expected shape (4, 4), got {T.shape}')
    seed = seed_vector(robot, seed)
    cands = general_6r_q(robot, T)
    _, EP, EO = pose_error(kin.end_pose(robot, cands), T)
    good = []
    for q, ep, eo in zip(cands, EP.tolist(), EO.tolist()):
        wrapped = (q + np.pi) % (2 * np.pi) - np.pi
        if ep <= position_tolerance and eo <= orientation_tolerance and not any(
                np.abs((wrapped - w + np.pi) % (2 * np.pi) - np.pi).max() < 1e-9
                for w, _, _ in good):
            good.append((wrapped, ep, eo))
    if not good:
        return IKResult(IKStatus.NO_SOLUTION, seed, np.inf, np.inf,
                        f'general_6r: none of {len(cands)} candidates meets the tolerances',
                        solver='analytic:general_6r')
    Q = np.array([w for w, _, _ in good])
    Q, inside = _k.shift_into_limits(Q, seed, robot.lower, robot.upper, robot.kernel_pack)
    order = np.lexsort((((Q - seed) ** 2).sum(axis=1), ~inside))
    Q, inside = Q[order], inside[order]
    errors = [good[i][1:] for i in order]
    best = int(np.argmax(inside)) if inside.any() else 0
    status = IKStatus.SUCCESS if inside.any() else IKStatus.JOINT_LIMITS
    return IKResult(status, Q[best], errors[best][0], errors[best][1],
                    '' if inside.any() else f'{len(Q)} solutions, none within the joint limits',
                    solutions=Q, within_limits=inside, solver='analytic:general_6r')
