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

from .model import Arm, ErrorModel, nominal_arm
from .model import transforms_from_params
from ..robot import Robot
from ..transforms.axis_angle import rotation_vector_from_matrix

#: Relative size below which a pivoted column is not identifiable.
IDENTIFIABLE = 1e-4
#: Huber threshold, in sigmas of a measurement's residual.
HUBER = 3.0
#: Residual (sigmas) beyond which a measurement is reported an outlier.
OUTLIER = 6.0
#: Finite-difference steps of the identification Jacobian: metres, radians.
STEP = 1e-7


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
    """Residuals and their Jacobian for one data set (rows ``rows`` of it)."""

    def __init__(self, model, device_ref, marker_ref, Q, Y, R, sigma_p, sigma_a):
        self.model, self.device_ref, self.marker_ref = model, device_ref, marker_ref
        self.Q, self.Y, self.R = Q, Y, R
        self.sigma_p, self.sigma_a = sigma_p, sigma_a
        self.width = 6 if R is not None else 3

    def residuals(self, x):
        """Return the position (then rotation-vector) errors in sigmas, (N, 3 or 6).

        A batch of x (P, size) gives (P, N, w).
        """
        T = _predict(self.model, x, self.device_ref, self.marker_ref, self.Q)
        e = (self.Y - T[..., :3, 3]) / self.sigma_p
        if self.R is None:
            return e
        rot = rotation_vector_from_matrix(np.swapaxes(T[..., :3, :3], -1, -2) @ self.R,
                                          check=False)
        return np.concatenate([e, rot / self.sigma_a], axis=-1)

    def jacobian(self, x, active):
        """Return d residuals / d x[active], (N * width, len(active)).

        Central differences, every perturbed x evaluated in one batch.
        """
        active = list(active)
        X = np.repeat(x[None], 2 * len(active), axis=0)
        for c, k in enumerate(active):
            X[2 * c, k] += STEP
            X[2 * c + 1, k] -= STEP
        r = self.residuals(X).reshape(len(active), 2, -1)
        return ((r[:, 0] - r[:, 1]) / (2 * STEP)).T


def _weights(r):
    """Huber weights per measurement from its residual rows r (N, w), in sigmas."""
    norm = np.linalg.norm(r, axis=1) / np.sqrt(r.shape[1])
    return np.where(norm <= HUBER, 1.0, HUBER / np.maximum(norm, 1e-300))


def _levenberg_marquardt(problem, x, active, robust, iterations=50):
    """Return x with x[active] fitted (robust: Huber-weighted), and the last J and weights."""
    lam = 1e-3
    r = problem.residuals(x)
    w = _weights(r) if robust else np.ones(len(r))
    cost = float(np.sum(w[:, None] * r ** 2))
    for _ in range(iterations):
        J = problem.jacobian(x, active)
        W = np.repeat(w, problem.width)
        A = J.T @ (W[:, None] * J)
        g = J.T @ (W * r.ravel())
        step_taken = converged = False
        while lam < 1e12:
            step = np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), -g)
            trial = x.copy()
            trial[active] += step
            rt = problem.residuals(trial)
            wt = _weights(rt) if robust else np.ones(len(rt))
            ct = float(np.sum(wt[:, None] * rt ** 2))
            if ct < cost:
                converged = cost - ct < 1e-10 * cost
                x, r, w, cost, lam, step_taken = trial, rt, wt, ct, max(lam / 10, 1e-12), True
                break
            lam *= 10
        if not step_taken or converged or np.max(np.abs(step)) < 1e-12:
            break
    J = problem.jacobian(x, active)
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
              sigma_angle: float = 5e-4, robust: bool = True, folds: int = 5,
              _with_cv: bool = True) -> Calibration:
    """Fit the arm's errors to measurements; return the :class:`Calibration`.

    ``Q`` (N, n): joint values (rad, m); ``Y`` (N, 3): the marker's positions in the device
    frame (m); ``R`` (N, 3, 3) or None: its orientations (pose mode). ``sigma_position`` (m)
    and ``sigma_angle`` (rad) weight the two. ValueError names bad input.
    """
    Q, Y = np.asarray(Q, float), np.asarray(Y, float)
    if Q.ndim != 2 or Q.shape[1] != robot.n or Y.shape != (len(Q), 3):
        raise ValueError(f'measurements: expected joints (N, {robot.n}) and positions (N, 3), '
                         f'got {Q.shape} and {Y.shape}')
    if not (np.isfinite(Q).all() and np.isfinite(Y).all()):
        raise ValueError('measurements: NaN or infinite values')
    pose = R is not None
    model = ErrorModel(nominal_arm(robot), robot.joint_names, pose)
    flange = nominal_arm(robot).forward(Q)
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
    x, _, _ = _levenberg_marquardt(problem, x, outer, robust)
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
    if _with_cv and folds > 1 and len(Q) >= 2 * folds:
        report['cross_validated_rms'] = _cross_validated(robot, Q, Y, R, sigma_position,
                                                         sigma_angle, robust, folds)
    return cal


def _units(problem):
    """Row scale back from sigmas to metres and radians."""
    u = [problem.sigma_p] * 3 + ([problem.sigma_a] * 3 if problem.width == 6 else [])
    return np.array(u)


def _cross_validated(robot, Q, Y, R, sigma_p, sigma_a, robust, folds):
    """(position RMS, angle RMS) of each fold's held-out rows under the others' fit."""
    idx = np.arange(len(Q))
    errs = []
    for f in range(folds):
        test = idx[f::folds]
        train = np.setdiff1d(idx, test)
        cal = calibrate(robot, Q[train], Y[train], None if R is None else R[train], sigma_p,
                        sigma_a, robust, _with_cv=False)
        T = cal.predict(Q[test])
        e = Y[test] - T[:, :3, 3]
        if R is not None:
            rot = rotation_vector_from_matrix(np.swapaxes(T[:, :3, :3], -1, -2) @ R[test],
                                              check=False)
            e = np.concatenate([e, rot], axis=1)
        errs.append(e)
    e = np.concatenate(errs)
    return _rms(e, e.shape[1])


def held_out_rms(cal: Calibration, Q, Y) -> float:
    """Position RMS (m) of the fitted arm on other measurements."""
    return float(np.sqrt(np.mean(np.sum((cal.predict(Q)[:, :3, 3] - Y) ** 2, axis=1))))
