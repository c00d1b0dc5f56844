"""Identification: the arm's errors from measured marker poses (or positions).

1. **Registration** (no guess from the user): the nominal arm's flange positions are matched
   to the measured ones by the closed-form rigid fit (Kabsch / Horn: the SVD of their
   cross-covariance), giving the device -> frame 0 transform; then the device and marker
   alone are refined.
2. **Identifiable parameters**: the identification Jacobian at that point, each column scaled
   to unit length, is reduced by QR with column pivoting; a column whose remaining part is
   below :data:`IDENTIFIABLE` of the first pivot's is what the data cannot see (a zero offset
   the device frame absorbs, the marker's rotation from positions): held at nominal, named.
3. **Fit**: Levenberg-Marquardt on the identifiable set, residuals scaled by the measurement
   sigmas, with Huber weights (threshold :data:`HUBER` sigmas) against gross outliers;
   measurements beyond :data:`OUTLIER` sigmas at the end are named (0-based rows).

The report has RMS before (nominal arm, device and marker fitted) and after, each estimate
with its standard error, the condition number, the parameters left out, a k-fold
cross-validated residual and the outliers.
"""

from dataclasses import dataclass, field
from typing import Dict

import numpy as np

from .model import apply, Arm, ErrorModel, nominal_arm
from .model import transforms_from_params
from ..robot import Robot
from ..transforms.axis_angle import rotation_vector_from_matrix
from ..transforms.rotations import skew

#: Relative size below which a pivoted column is not identifiable.
IDENTIFIABLE = 1e-4
#: Huber threshold, in sigmas of a measurement's residual.
HUBER = 3.0
#: Residual (sigmas) beyond which a measurement is reported an outlier.
OUTLIER = 6.0


@dataclass
class Calibration:
    """A fitted arm: its error model, the errors x, the active names and the report."""

    model: ErrorModel
    x: np.ndarray
    device_ref: np.ndarray
    marker_ref: np.ndarray
    report: Dict = field(default_factory=dict)
    #: per measurement, the position error (m) before (nominal arm) and after the fit
    errors_before: np.ndarray = None
    errors_after: np.ndarray = None

    def predict(self, Q):
        """T_device_marker (N, 4, 4) of the fitted arm for joint values Q (N, n)."""
        return _predict(self.model, self.x, self.device_ref, self.marker_ref, Q)


def _predict(model, x, device_ref, marker_ref, Q):
    """T_device_marker (N, 4, 4) under the errors x; for a batch X (P, size): (P, N, 4, 4)."""
    X = np.atleast_2d(x)
    h, r, M, dq = model.arms_of(X)
    Qb = np.asarray(Q, float)[None] + dq[:, None, :]
    T = Arm(h, r, model.arm.kinds, M).forward(Qb)
    device = device_ref @ transforms_from_params(X[:, model.columns()[4]])
    marker = model.markers_of(X)
    T = device[:, None] @ T @ (marker_ref @ marker)[:, None]
    return T if np.ndim(x) == 2 else T[0]


def kabsch(P, Y):
    """Return T (4, 4) minimizing sum |T P_k - Y_k|^2 over rigid motions (P, Y: (N, 3))."""
    cp, cy = P.mean(axis=0), Y.mean(axis=0)
    U, _, Vt = np.linalg.svd((P - cp).T @ (Y - cy))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, cy - R @ cp
    return T


class _Problem:
    """Residuals and their Jacobian for one data set."""

    def __init__(self, model, device_ref, marker_ref, Q, Y, R, sigma_p, sigma_a):
        self.model, self.device_ref, self.marker_ref = model, device_ref, marker_ref
        self.Q, self.Y, self.R = Q, Y, R
        self.sigma_p, self.sigma_a = sigma_p, sigma_a
        self.width = 6 if R is not None else 3

    def residuals(self, x):
        """Return the position (then rotation-vector) errors in sigmas, (N, 3 or 6).

        A batch of x (P, size) gives (P, N, w).
        """
        return self._residuals_of(_predict(self.model, x, self.device_ref, self.marker_ref,
                                           self.Q))

    def _residuals_of(self, T):
        e = (self.Y - T[..., :3, 3]) / self.sigma_p
        if self.R is None:
            return e
        rot = rotation_vector_from_matrix(np.swapaxes(T[..., :3, :3], -1, -2) @ self.R,
                                          check=False)
        return np.concatenate([e, rot / self.sigma_a], axis=-1)

    def jacobian(self, x, active):
        """Return d residuals / d x[active], (N * width, len(active)), analytic."""
        return self.evaluate(x, active)[1]

    def evaluate(self, x, active):
        """Return (the residuals (N, width), their Jacobian in x[active]) from one pass.

        Each parameter moves T_device_marker by a twist xi = (omega, v) in the device frame,
        delta T = [xi] T (:func:`_twists`); the marker's position p then moves by
        omega x p + v and its rotation by omega, so the position residual's derivative is
        -(omega x p + v) / sigma_p and the rotation residual phi's is
        -J_l(phi)^-1 R^T omega / sigma_a (J_l the left Jacobian of SO(3)).
        """
        active = list(active)
        T, xi = _twists(self.model, x, self.device_ref, self.marker_ref, self.Q)
        r = self._residuals_of(T)
        xi = xi[:, active]                                   # (N, k, 6)
        p = T[:, None, :3, 3]
        dp = _cross(xi[..., :3], p) + xi[..., 3:]
        parts = [-dp / self.sigma_p]
        if self.R is not None:
            phi = r[:, 3:] * self.sigma_a
            A = _left_jacobian_inverse(phi) @ np.swapaxes(T[:, :3, :3], -1, -2)
            parts.append(-apply(A[:, None], xi[..., :3]) / self.sigma_a)
        J = np.concatenate(parts, axis=-1)                   # (N, k, width)
        return r, np.swapaxes(J, 1, 2).reshape(-1, len(active))


def _left_jacobian(w):
    """J_l (..., 3, 3) of rotation vectors w (..., 3): d exp(w) = [J_l(w) dw] exp(w)."""
    t = np.linalg.norm(w, axis=-1)[..., None, None]
    small = t < 1e-4
    ts = np.where(small, 1.0, t)
    a = np.where(small, 0.5 - t ** 2 / 24, (1 - np.cos(ts)) / ts ** 2)
    b = np.where(small, 1 / 6 - t ** 2 / 120, (ts - np.sin(ts)) / ts ** 3)
    S = skew(w)
    return np.eye(3) + a * S + b * (S @ S)


def _left_jacobian_inverse(w):
    """J_l(w)^-1 (..., 3, 3): log(exp(d) exp(w)) = w + J_l(w)^-1 d to first order."""
    t = np.linalg.norm(w, axis=-1)[..., None, None]
    small = t < 1e-4
    ts = np.where(small, 1.0, t)
    c = np.where(small, 1 / 12 + t ** 2 / 720,
                 1 / ts ** 2 - (1 + np.cos(ts)) / (2 * ts * np.sin(ts)))
    S = skew(w)
    return np.eye(3) - 0.5 * S + c * (S @ S)


def _cross(a, b):
    """Return a x b over the last axis, broadcast (numpy's cross costs more at these sizes)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _adjoint(R, p, xi):
    """Ad_T xi = (R omega, R v + p x R omega) of twists xi (..., 6) by T = (R, p)."""
    w = apply(R, xi[..., :3])
    v = apply(R, xi[..., 3:]) + _cross(p, w)
    return np.concatenate([w, v], axis=-1)


def _params_twists(P):
    """Return the twists (6, 6) of T(P) = [R(w) | t]'s six parameters, in the frame before it.

    Rows: d/dw_k, the rotation J_l(w) e_k about t's point: (u, t x u); d/dt_k: (0, e_k).
    """
    U = _left_jacobian(P[:3]).T                               # rows u_k = J_l(w) e_k
    rot = np.concatenate([U, _cross(P[3:6], U)], axis=1)
    move = np.concatenate([np.zeros((3, 3)), np.eye(3)], axis=1)
    return np.concatenate([rot, move])


def _twists(model, x, device_ref, marker_ref, Q):
    """Return (T_device_marker (N, 4, 4), each parameter's twist (N, size, 6)).

    delta T = [xi_k] T dx_k, xi_k in the device frame. A joint's zero offset moves it by
    its twist xi_i = (h_i, r_i x h_i) (revolute; (0, h_i) prismatic) carried by P_{i-1}; a
    change of its line (h_i turned about r_i, or r_i moved) by conjugation, E_i ->
    C E_i C^-1, whose twist is Ad_{P_{i-1}} eta - Ad_{P_i} eta with eta C's generator.
    """
    cols_dq, cols_tilt, cols_shift, cols_end, cols_dev, cols_mk = model.columns()
    h, r, M, dq = (a[0] for a in model.arms_of(x[None]))
    arm = Arm(h, r, model.arm.kinds, M)
    Rs, ps = arm.frames(np.asarray(Q, float) + dq)           # (N, n + 1, 3, 3), (N, n + 1, 3)
    N = len(Rs)
    D = device_ref @ model.device_of(x)
    xi0 = np.zeros((N, model.size, 6))                       # in frame 0
    n, revolute = model.n, np.array([k == 'R' for k in model.arm.kinds])
    e = np.stack([model.e1, model.e2], axis=1)               # (n, 2, 3)
    T_tilt = x[cols_tilt]
    W = T_tilt[:, 0, None] * model.e1 + T_tilt[:, 1, None] * model.e2
    U = apply(_left_jacobian(W)[:, None], e)                 # (n, 2, 3): d h / d tilt_k
    G = np.zeros((n, 5, 6))                    # per joint: its own twist, then each eta
    G[:, 0, :3] = np.where(revolute[:, None], h, 0.0)
    G[:, 0, 3:] = np.where(revolute[:, None], _cross(r, h), h)
    G[:, 1:3, :3], G[:, 1:3, 3:] = U, _cross(r[:, None], U)
    G[:, 3:5, 3:] = e                                         # a line moved along e_k
    before = _adjoint(Rs[:, :n, None], ps[:, :n, None], G)   # (N, n, 5, 6)
    after = _adjoint(Rs[:, 1:, None], ps[:, 1:, None], G[:, 1:])
    xi0[:, cols_dq] = before[:, :, 0]
    xi0[:, cols_tilt.ravel()] = (before[:, :, 1:3] - after[:, :, :2]).reshape(N, -1, 6)
    rev = np.flatnonzero(revolute)
    xi0[:, cols_shift[rev].ravel()] = (before[:, rev, 3:5] -
                                       after[:, rev, 2:4]).reshape(N, -1, 6)
    M_nom = model.arm.M
    R_e = Rs[:, -1] @ M_nom[:3, :3]                          # the frame before T(end)
    p_e = apply(Rs[:, -1], M_nom[:3, 3]) + ps[:, -1]
    xi0[:, cols_end] = _adjoint(R_e[:, None], p_e[:, None], _params_twists(x[cols_end]))
    xi = _adjoint(D[:3, :3], D[:3, 3], xi0)                   # into the device frame
    xi[:, cols_dev] = _adjoint(device_ref[:3, :3], device_ref[:3, 3],
                               _params_twists(x[cols_dev]))
    T_ref = D @ arm.end_of(Rs[:, -1], ps[:, -1]) @ marker_ref   # the frame before the marker
    marker = _params_twists(x[cols_mk]) if model.pose else _params_twists(
        np.concatenate([np.zeros(3), x[cols_mk]]))[3:]
    xi[:, cols_mk] = _adjoint(T_ref[:, None, :3, :3], T_ref[:, None, :3, 3], marker)
    T = T_ref @ model.markers_of(x[None])[0]
    return T, xi


def _weights(r):
    """Huber weights per measurement from its residual rows r (N, w), in sigmas."""
    norm = np.linalg.norm(r, axis=1) / np.sqrt(r.shape[1])
    return np.where(norm <= HUBER, 1.0, HUBER / np.maximum(norm, 1e-300))


def _levenberg_marquardt(problem, x, active, robust, iterations=50, tol=1e-10):
    """Return x with x[active] fitted (robust: Huber-weighted), and J there and the weights.

    Stops when a step lowers the cost by less than ``tol`` of it. Every trial is evaluated
    with its Jacobian (:meth:`_Problem.evaluate`): most are taken.
    """
    lam = 1e-3
    r, J = problem.evaluate(x, active)
    w = _weights(r) if robust else np.ones(len(r))
    cost = float(np.sum(w[:, None] * r ** 2))
    for _ in range(iterations):
        W = np.repeat(w, problem.width)
        A = J.T @ (W[:, None] * J)
        g = J.T @ (W * r.ravel())
        step_taken = converged = False
        while lam < 1e12:
            step = np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), -g)
            trial = x.copy()
            trial[active] += step
            rt, Jt = problem.evaluate(trial, active)
            wt = _weights(rt) if robust else np.ones(len(rt))
            ct = float(np.sum(wt[:, None] * rt ** 2))
            if ct < cost:
                converged = cost - ct < tol * cost
                x, r, J, w, cost = trial, rt, Jt, wt, ct
                lam, step_taken = max(lam / 10, 1e-12), True
                break
            if ct - cost <= tol * cost:      # no lower at round-off: the optimum
                converged = True
                break
            lam *= 10
        if not step_taken or converged or np.max(np.abs(step)) < 1e-12:
            break
    return x, J, w


def identifiable(J, names, tol=IDENTIFIABLE):
    """Return (indices kept, names left out) by QR with column pivoting of the scaled J."""
    norms = np.linalg.norm(J, axis=0)
    A = J / np.where(norms > 0, norms, 1.0)
    remaining = list(range(A.shape[1]))
    kept, first = [], None
    A = A.copy()
    while remaining:
        lengths = np.linalg.norm(A[:, remaining], axis=0)
        j = int(np.argmax(lengths))
        if first is None:
            first = lengths[j]
        if norms[remaining[j]] == 0 or lengths[j] < tol * first:
            break
        col = remaining.pop(j)
        kept.append(col)
        u = A[:, col] / np.linalg.norm(A[:, col])
        A[:, remaining] -= np.outer(u, u @ A[:, remaining])
    left = sorted(set(range(J.shape[1])) - set(kept))
    return sorted(kept), [names[k] for k in left]


def _rms(r, width):
    """(position RMS (m units of sigma), angle RMS) of residual rows r (N, width)."""
    p = float(np.sqrt(np.mean(np.sum(r[:, :3] ** 2, axis=1))))
    a = float(np.sqrt(np.mean(np.sum(r[:, 3:] ** 2, axis=1)))) if width == 6 else None
    return p, a


def calibrate(robot: Robot, Q, Y, R=None, sigma_position: float = 5e-5,
              sigma_angle: float = 5e-4, robust: bool = True,
              folds: int = 5) -> Calibration:
    """Fit the arm's errors to measurements; return the :class:`Calibration`.

    ``Q`` (N, n): joint values (rad, m); ``Y`` (N, 3): the marker's positions in the device
    frame (m); ``R`` (N, 3, 3) or None: its orientations (pose mode). ``sigma_position`` (m)
    and ``sigma_angle`` (rad) weight the two. ``folds``: the k of the report's k-fold
    cross-validated residual (below 2: none). ValueError names bad input.
    """
    Q, Y = np.asarray(Q, float), np.asarray(Y, float)
    if Q.ndim != 2 or Q.shape[1] != robot.n or Y.shape != (len(Q), 3):
        raise ValueError(f'measurements: expected joints (N, {robot.n}) and positions (N, 3), '
                         f'got {Q.shape} and {Y.shape}')
    if not (np.isfinite(Q).all() and np.isfinite(Y).all()):
        raise ValueError('measurements: NaN or infinite values')
    pose = R is not None
    model = ErrorModel(nominal_arm(robot), robot.joint_names, pose)
    flange = model.arm.forward(Q)
    device_ref = kabsch(flange[:, :3, 3], Y)
    marker_ref = np.eye(4)
    if pose:
        R = np.asarray(R, float)
        # the marker's rotation on the flange, averaged over the rows (chordal mean)
        M = np.sum(np.swapaxes(device_ref[None, :3, :3] @ flange[:, :3, :3], -1, -2) @ R,
                   axis=0)
        U, _, Vt = np.linalg.svd(M)
        marker_ref[:3, :3] = U @ np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))]) @ Vt
    problem = _Problem(model, device_ref, marker_ref, Q, Y, R, sigma_position, sigma_angle)
    x = np.zeros(model.size)
    outer = [k for k, n in enumerate(model.names) if n.startswith(('device.', 'marker.'))]
    # the start of the fit, and the nominal arm's residuals, by plain least squares: on an
    # arm millimetres off every row is past Huber's threshold, where its weights converge
    # slowly (the robust fit below refits the device and the marker with the arm)
    x, _, _ = _levenberg_marquardt(problem, x, outer, False, tol=1e-6)
    before = problem.residuals(x)
    kept, left = identifiable(problem.jacobian(x, range(model.size)), model.names)
    if not pose:                      # positions cannot see the marker's orientation
        left = left + ['marker.rx', 'marker.ry', 'marker.rz']
    if len(Q) * problem.width <= len(kept):
        raise ValueError(f'measurements: {len(Q)} rows give {len(Q) * problem.width} values, '
                         f'not more than the {len(kept)} identifiable parameters')
    x, J, w = _levenberg_marquardt(problem, x, kept, robust)
    after = problem.residuals(x)
    W = np.repeat(w, problem.width)
    A = J.T @ (W[:, None] * J)
    dof = max(after.size - len(kept), 1)
    s2 = float(np.sum(W * after.ravel() ** 2) / dof)
    cov = np.linalg.pinv(A) * s2
    sv = np.linalg.svd(J / np.linalg.norm(J, axis=0), compute_uv=False)
    norm_rows = np.linalg.norm(after, axis=1) / np.sqrt(problem.width)
    report = {
        'rows': len(Q), 'mode': 'pose' if pose else 'position',
        'rms_before': _rms(before * _units(problem), problem.width),
        'rms_after': _rms(after * _units(problem), problem.width),
        'condition_number': float(sv[0] / sv[-1]),
        'parameters': {model.names[k]: {'estimate': float(x[k]),
                                        'standard_error': float(np.sqrt(max(cov[i, i], 0)))}
                       for i, k in enumerate(kept)},
        'left_out': left,
        'outliers': [int(k) for k in np.flatnonzero(norm_rows > OUTLIER)],
    }
    cal = Calibration(model, x, device_ref, marker_ref, report,
                      np.linalg.norm(before[:, :3], axis=1) * sigma_position,
                      np.linalg.norm(after[:, :3], axis=1) * sigma_position)
    if folds > 1 and len(Q) >= 2 * folds:
        report['cross_validated_rms'] = _cross_validated(problem, x, kept, w, J, folds)
    return cal


def _units(problem):
    """Row scale back from sigmas to metres and radians."""
    u = [problem.sigma_p] * 3 + ([problem.sigma_a] * 3 if problem.width == 6 else [])
    return np.array(u)


def _cross_validated(problem, x, kept, w, J, folds):
    """(position RMS, angle RMS) of each fold's held-out rows under the others' fit.

    Each fold's fit is one Gauss-Newton step from the whole data's fit ``x`` on the other
    rows (their Jacobian J and robust weights w at x): the whole fit is that close to each
    fold's optimum that the step lands on it to second order.
    """
    p = problem
    idx = np.arange(len(p.Q))
    r = p.residuals(x).ravel()
    errs = []
    for f in range(folds):
        test = idx[f::folds]
        rows = idx[idx % folds != f]
        sel = (rows[:, None] * p.width + np.arange(p.width)).ravel()
        Jt, Wt = J[sel], np.repeat(w[rows], p.width)
        step = np.linalg.lstsq(np.sqrt(Wt)[:, None] * Jt, -np.sqrt(Wt) * r[sel],
                               rcond=None)[0]
        x_f = x.copy()
        x_f[kept] += step
        held = _Problem(p.model, p.device_ref, p.marker_ref, p.Q[test], p.Y[test],
                        None if p.R is None else p.R[test], p.sigma_p, p.sigma_a)
        errs.append(held.residuals(x_f) * _units(p))
    e = np.concatenate(errs)
    return _rms(e, e.shape[1])


def held_out_rms(cal: Calibration, Q, Y) -> float:
    """Position RMS (m) of the fitted arm on other measurements."""
    return float(np.sqrt(np.mean(np.sum((cal.predict(Q)[:, :3, 3] - Y) ** 2, axis=1))))
