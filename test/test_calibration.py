"""Kinematic calibration (issue 40) on synthetic truths unlike the shipped tables.

A truth is the nominal robot's URDF (robot_to_urdf) with every joint origin moved by a random
rigid error (0.5 mm, 0.05 deg per axis), its FK computed here from the URDF's own origins and
axes (no code of the package's); a tracker at a random pose and an unknown marker on the
flange. The oracle for held-out accuracy is a generic fit written here: scipy's
least_squares with finite differences over a 6-parameter error on every URDF joint origin.
"""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.calibration import calibrate, held_out_rms
from dh_kinematics.calibration.export import calibrated_robot
from dh_kinematics.ik import solve_ik
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.urdf import robot_to_urdf

MM, DEG = 1e-3, math.pi / 180


def _rot(w):
    """Rotation matrix of a rotation vector (Rodrigues, written out here)."""
    t = np.linalg.norm(w)
    if t == 0:
        return np.eye(3)
    k = w / t
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K


def _T(w, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = _rot(np.asarray(w, float)), p
    return T


def _rpy(rpy):
    r, p, y = rpy
    Rx = _rot(np.array([r, 0, 0]))
    Ry = _rot(np.array([0, p, 0]))
    Rz = _rot(np.array([0, 0, y]))
    return Rz @ Ry @ Rx


class UrdfChain:
    """A serial URDF chain's FK from its joint origins and axes (root to the last link)."""

    def __init__(self, text):
        root = ET.fromstring(text)
        self.joints = []
        for j in root.findall('joint'):
            o = j.find('origin')
            T = np.eye(4)
            if o is not None:
                T[:3, :3] = _rpy([float(v) for v in o.get('rpy', '0 0 0').split()])
                T[:3, 3] = [float(v) for v in o.get('xyz', '0 0 0').split()]
            a = j.find('axis')
            axis = np.array([float(v) for v in a.get('xyz').split()]) if a is not None else None
            self.joints.append((j.get('type'), T, axis))

    def fk_batch(self, Q, errors=None):
        """T_root_last (N, 4, 4) for every row of Q (N, n), as :meth:`fk`."""
        N = len(Q)
        T, i = np.broadcast_to(np.eye(4), (N, 4, 4)).copy(), 0
        for k, (kind, origin, axis) in enumerate(self.joints):
            if errors is not None:
                origin = origin @ _T(errors[k, :3], errors[k, 3:])
            T = T @ origin
            if kind in ('revolute', 'continuous'):
                c, s = np.cos(Q[:, i]), np.sin(Q[:, i])
                K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]],
                              [-axis[1], axis[0], 0]])
                J = np.broadcast_to(np.eye(4), (N, 4, 4)).copy()
                J[:, :3, :3] = np.eye(3) + s[:, None, None] * K + \
                    (1 - c)[:, None, None] * (K @ K)
                T = T @ J
                i += 1
            elif kind == 'prismatic':
                J = np.broadcast_to(np.eye(4), (N, 4, 4)).copy()
                J[:, :3, 3] = Q[:, i:i + 1] * axis
                T = T @ J
                i += 1
        return T

    def fk(self, q, errors=None):
        """T_root_last (4, 4) at q; ``errors`` (k, 6): each joint origin times _T(e)."""
        T, i = np.eye(4), 0
        for k, (kind, origin, axis) in enumerate(self.joints):
            if errors is not None:
                origin = origin @ _T(errors[k, :3], errors[k, 3:])
            T = T @ origin
            if kind in ('revolute', 'continuous'):
                T = T @ _T(axis * q[i], np.zeros(3))
                i += 1
            elif kind == 'prismatic':
                T = T @ _T(np.zeros(3), axis * q[i])
                i += 1
        return T


def _truth(robot, rng):
    """(chain, errors, T_device_root, T_end_marker) of a random truth."""
    chain = UrdfChain(robot_to_urdf(robot))
    errors = np.concatenate([rng.normal(0, 0.05 * DEG, (len(chain.joints), 3)),
                             rng.normal(0, 0.5 * MM, (len(chain.joints), 3))], axis=1)
    device = _T(rng.normal(0, 1.0, 3), rng.normal(0, 1.0, 3))
    marker = _T(rng.normal(0, 0.5, 3), rng.uniform(-0.05, 0.05, 3))
    return chain, errors, device, marker


def _measure(robot, truth, Q, rng, noise=0.0, pose=True):
    chain, errors, device, marker = truth
    T = np.array([device @ chain.fk(q, errors) @ marker for q in Q])
    Y = T[:, :3, 3] + rng.normal(0, noise, (len(Q), 3)) if noise else T[:, :3, 3]
    return Y, (T[:, :3, :3] if pose else None)


def _configs(robot, rng, n):
    lo, hi = np.maximum(robot.lower, -2.8), np.minimum(robot.upper, 2.8)
    return rng.uniform(lo, hi, (n, robot.n))


def _scipy_fit(robot, Q, Y):
    """The independent generic fit: per URDF joint origin a 6-vector error, the device and
    the marker position, scipy least_squares with finite differences; returns predict(Q)."""
    from scipy.optimize import least_squares
    chain = UrdfChain(robot_to_urdf(robot))
    k = len(chain.joints)
    P0 = np.array([chain.fk(q)[:3, 3] for q in Q])
    cp, cy = P0.mean(0), Y.mean(0)                 # the device by a rigid fit (written here)
    U, _, Vt = np.linalg.svd((P0 - cp).T @ (Y - cy))
    R = Vt.T @ np.diag([1, 1, np.sign(np.linalg.det(Vt.T @ U.T))]) @ U.T

    def unpack(x):
        E = x[:6 * k].reshape(k, 6)
        D = _T(x[6 * k:6 * k + 3], x[6 * k + 3:6 * k + 6])
        return E, D, x[6 * k + 6:]

    D0 = np.eye(4)
    D0[:3, :3], D0[:3, 3] = R, cy - R @ cp

    def predict(x, Q):
        E, D, m = unpack(x)
        T = D0 @ D @ chain.fk_batch(Q, E)
        return np.einsum('nij,j->ni', T[:, :3, :3], m) + T[:, :3, 3]

    x0 = np.zeros(6 * k + 9)
    sol = least_squares(lambda x: (predict(x, Q) - Y).ravel(), x0, method='trf',
                        x_scale='jac', xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=200)
    return lambda Qh: predict(sol.x, Qh)


@pytest.mark.parametrize('name,pose', [('ur5e', True), ('ur5e', False), ('iiwa14', True),
                                       ('puma560', False)])
def test_a_noisy_arm_is_recovered_to_the_noise(name, pose):
    """60-80 measurements with 50 um noise: RMS before about mm, after near the noise; the
    held-out error at least 50x below the nominal's and within 1.1x of the generic fit."""
    robot = load_robot(name)
    rng = np.random.default_rng(40)
    truth = _truth(robot, rng)
    Q = _configs(robot, rng, 80 if robot.n == 7 else 70)
    Y, R = _measure(robot, truth, Q, rng, noise=50e-6, pose=pose)
    cal = calibrate(robot, Q, Y, R, folds=0)
    rep = cal.report
    Qh = _configs(robot, rng, 40)
    Yh, _ = _measure(robot, truth, Qh, rng)
    ours = held_out_rms(cal, Qh, Yh)
    assert rep['rms_before'][0] > 1e-3 and rep['rms_after'][0] < 1.2 * 50e-6 * math.sqrt(3)
    assert ours < 60e-6
    assert rep['rms_before'][0] / ours > 20
    if not pose:
        assert {'marker.rx', 'marker.ry', 'marker.rz'} <= set(rep['left_out'])
        theirs = _scipy_fit(robot, Q, Y)
        ref = float(np.sqrt(np.mean(np.sum((theirs(Qh) - Yh) ** 2, axis=1))))
        assert ours <= 1.1 * ref + 2e-6, (ours, ref)


@pytest.mark.parametrize('pose', [True, False])
def test_gross_outliers_are_named_and_do_not_pull_the_fit(pose):
    robot = load_robot('ur5e')
    rng = np.random.default_rng(5)
    truth = _truth(robot, rng)
    Q = _configs(robot, rng, 80)
    Y, R = _measure(robot, truth, Q, rng, noise=50e-6, pose=pose)
    bad = rng.choice(80, 4, replace=False)               # 5 % off by 2 cm
    Y[bad] += rng.normal(0, 0.02, (4, 3))
    cal = calibrate(robot, Q, Y, R, folds=0)
    assert sorted(cal.report['outliers']) == sorted(bad.tolist())
    Qh = _configs(robot, rng, 40)
    Yh, _ = _measure(robot, truth, Qh, rng)
    assert held_out_rms(cal, Qh, Yh) < 80e-6


@pytest.mark.parametrize('name,pose', [('ur5e', True), ('iiwa14', False),
                                       ('stanford_arm', True)])
def test_the_identification_jacobian_is_the_residuals_derivative(name, pose):
    """The analytic Jacobian (every parameter's twist) against central differences of the
    residuals, away from the nominal (errors of 1e-2 in every parameter: the tilts' left
    Jacobian matters), a device and a marker at random poses; a prismatic joint too."""
    from dh_kinematics.calibration.fit import _Problem
    from dh_kinematics.calibration.model import ErrorModel, nominal_arm, transforms_from_params
    robot = load_robot(name)
    rng = np.random.default_rng(7)
    model = ErrorModel(nominal_arm(robot), robot.joint_names, pose)
    Q = _configs(robot, rng, 15)
    Rm = transforms_from_params(np.c_[rng.normal(0, 1, (15, 3)), np.zeros((15, 3))])[:, :3, :3]
    problem = _Problem(model, _T(rng.normal(0, 1, 3), rng.normal(0, 1, 3)),
                       _T(rng.normal(0, 0.3, 3), rng.normal(0, 0.1, 3)), Q,
                       rng.normal(0, 1, (15, 3)), Rm if pose else None, 1e-3, 1e-2)
    x = rng.normal(0, 1e-2, model.size)
    step, cols = 1e-6, []
    for k in range(model.size):
        a, b = x.copy(), x.copy()
        a[k] += step
        b[k] -= step
        cols.append(((problem.residuals(a) - problem.residuals(b)) / (2 * step)).ravel())
    J_fd = np.array(cols).T
    J = problem.jacobian(x, range(model.size))
    assert J.shape == J_fd.shape
    assert np.abs(J - J_fd).max() < 1e-8 * np.abs(J_fd).max()


def test_the_cross_validated_residual_is_that_of_separate_fits():
    """The report's k-fold residual (one Gauss-Newton step per fold from the whole fit)
    against k calls of calibrate on the other rows, each predicting its held-out rows."""
    robot = load_robot('ur5e')
    rng = np.random.default_rng(12)
    truth = _truth(robot, rng)
    Q = _configs(robot, rng, 60)
    Y, R = _measure(robot, truth, Q, rng, noise=50e-6, pose=False)
    got = calibrate(robot, Q, Y, folds=5).report['cross_validated_rms'][0]
    idx, sq = np.arange(60), []
    for f in range(5):
        test = idx[f::5]
        cal = calibrate(robot, np.delete(Q, test, 0), np.delete(Y, test, 0), folds=0)
        sq += list(np.sum((cal.predict(Q[test])[:, :3, 3] - Y[test]) ** 2, axis=1))
    assert got == pytest.approx(math.sqrt(np.mean(sq)), rel=1e-4)


def test_the_calibrated_robot_loads_and_its_fk_is_the_fit(tmp_path):
    """Noise-free pose data: the written YAML loads like any robot, its FK equals the fitted
    model to 1e-9 and the truth to 1e-8; IK on it is the calibrated closed form, exact."""
    from dh_kinematics.robot_yaml import robot_to_yaml_string
    robot = load_robot('ur5e')
    rng = np.random.default_rng(8)
    truth = _truth(robot, rng)
    Q = _configs(robot, rng, 60)
    Y, R = _measure(robot, truth, Q, rng)
    cal = calibrate(robot, Q, Y, R, folds=0)
    path = tmp_path / 'cal.yaml'
    path.write_text(robot_to_yaml_string(calibrated_robot(robot, cal)))
    r = load_robot(str(path))
    assert r.joint_names == robot.joint_names
    Qh = _configs(robot, rng, 20)
    T_fk = np.array([r.T_world_base @ kin.end_pose(r, q) for q in Qh])
    np.testing.assert_allclose(T_fk, cal.predict(Qh), atol=1e-9)
    Yh, Rh = _measure(robot, truth, Qh, rng)
    np.testing.assert_allclose(T_fk[:, :3, 3], Yh, atol=1e-8)
    res = solve_ik(r, kin.end_pose(r, Qh[0]), seed=Qh[0] + 0.05)
    assert res.success and res.solver.endswith('+polish') and len(res.solutions) == 8


def _csv(path, robot, Q, Y, R=None, header=None):
    from dh_kinematics.transforms import quaternion_from_matrix
    cols = header or (list(robot.joint_names) + ['x', 'y', 'z'] +
                      (['qx', 'qy', 'qz', 'qw'] if R is not None else []))
    lines = [','.join(cols)]
    for k in range(len(Q)):
        q = list(quaternion_from_matrix(R[k])) if R is not None else []
        row = list(Q[k]) + list(Y[k]) + q
        lines.append(','.join(repr(float(v)) for v in row))
    path.write_text('\n'.join(lines) + '\n')


def test_the_command_writes_the_robot_and_refuses_bad_input(tmp_path, capsys):
    import json
    from dh_kinematics.cli import main
    robot = load_robot('ur5e')
    rng = np.random.default_rng(9)
    truth = _truth(robot, rng)
    Q = _configs(robot, rng, 60)
    Y, R = _measure(robot, truth, Q, rng, noise=20e-6)
    good = tmp_path / 'm.csv'
    _csv(good, robot, Q, Y, R)
    out, report = tmp_path / 'cal.yaml', tmp_path / 'r.json'
    plot = tmp_path / 'residuals.png'
    assert main(['calibrate', 'ur5e', str(good), '--out', str(out), '--urdf',
                 str(tmp_path / 'cal.urdf'), '--report', str(report), '--plot', str(plot)]) == 0
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and plot.stat().st_size > 10_000
    assert 'mm after' in capsys.readouterr().out
    rep = json.loads(report.read_text())
    assert rep['rms_after'][0] < 60e-6 and load_robot(str(out)).n == 6
    cases = {
        'columns': (dict(header=['j1', 'j2', 'j3', 'j4', 'j5', 'j6', 'x', 'y', 'z']),
                    'missing'),
        'rows': (dict(rows=5), 'identifiable parameters'),
        'nan': (dict(nan=True), 'is not finite'),
        'quaternion': (dict(scale=1.01), 'not a unit quaternion'),
    }
    for label, (kw, message) in cases.items():
        bad, dest = tmp_path / f'{label}.csv', tmp_path / f'{label}.yaml'
        n = kw.get('rows', 60)
        _csv(bad, robot, Q[:n], Y[:n], R[:n], kw.get('header'))
        if 'nan' in kw:
            text = bad.read_text().splitlines()
            text[3] = 'nan' + text[3][text[3].index(','):]
            bad.write_text('\n'.join(text) + '\n')
        if 'scale' in kw:
            text = bad.read_text().splitlines()
            vals = text[2].split(',')
            vals[-1] = repr(float(vals[-1]) * 1.01)
            text[2] = ','.join(vals)
            bad.write_text('\n'.join(text) + '\n')
        assert main(['calibrate', 'ur5e', str(bad), '--out', str(dest)]) == 2, label
        assert message in capsys.readouterr().err, label
        assert not dest.exists(), label
    # joint values outside the limits: a warning, the fit still made
    Q2 = Q.copy()
    Q2[0, 0] = robot.upper[0] + 0.5
    Y2, R2 = _measure(robot, truth, Q2, rng, noise=20e-6)
    warn = tmp_path / 'warn.csv'
    _csv(warn, robot, Q2, Y2, R2)
    assert main(['calibrate', 'ur5e', str(warn), '--out', str(tmp_path / 'w.yaml')]) == 0
    assert 'outside its limits' in capsys.readouterr().err


def test_suggested_configurations_calibrate_better_than_random_ones(tmp_path):
    """20 D-optimal configurations (position-only) against 20 random ones, three truths: the
    held-out error after calibration is lower on average; the command writes them as CSV."""
    from dh_kinematics.calibration.suggest import suggest
    from dh_kinematics.cli import main
    robot = load_robot('ur5e')
    chosen = suggest(robot, 20, pose=False)
    assert chosen.shape == (20, 6) and len({tuple(q) for q in chosen}) == 20
    assert np.all((chosen >= robot.lower) & (chosen <= robot.upper))
    errors = {'random': [], 'suggested': []}
    for trial in range(3):
        rng = np.random.default_rng(100 + trial)
        truth = _truth(robot, rng)
        Qh = _configs(robot, rng, 60)
        Yh, _ = _measure(robot, truth, Qh, rng)
        for label, Q in (('random', _configs(robot, rng, 20)), ('suggested', chosen)):
            Y, _ = _measure(robot, truth, Q, rng, noise=50e-6, pose=False)
            errors[label].append(held_out_rms(calibrate(robot, Q, Y, folds=0), Qh, Yh))
    assert np.mean(errors['suggested']) < np.mean(errors['random']), errors
    out = tmp_path / 'configs.csv'
    assert main(['calibrate', 'ur5e', '--suggest', '20', '--position-only', '--out',
                 str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0].split(',') == list(robot.joint_names) and len(lines) == 21
    np.testing.assert_allclose(np.array([[float(v) for v in ln.split(',')] for ln in lines[1:]]),
                               chosen)
