"""Calibration (issue 40): the fit against scipy's least_squares, the command, --suggest.

Synthetic truths as in ``test/test_calibration.py``: every URDF joint origin of the nominal
arm moved by N(0, 0.5 mm) and N(0, 0.05 deg) per axis, a tracker at a random pose, an
unknown marker on the flange, 50 um noise on the positions; held-out accuracy on 40 other
configurations (noise-free).

* **The fit**, 60 rows: ``calibrate`` whole (registration, identifiable set, robust fit; no
  k-fold), and its identification fit alone (Levenberg-Marquardt with the analytic
  Jacobian) against scipy's ``least_squares`` (trf, finite differences, Huber loss at the
  same threshold) on the same residuals, parameters and start; both answers' held-out RMS.
* **The command**: ``dh-kinematics calibrate`` on a 60-row CSV (pose, writing the YAML, the
  URDF and the report), against ``dh-kinematics --help`` (the interpreter, numpy and the
  CLI's imports) in the same run.
* **--suggest** against random configurations of the same number: held-out RMS, medians
  over five truths.

    python bench/bench_calibration.py [--rounds 7]
"""

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), 'test'))

from test_calibration import _configs, _measure, _truth  # noqa: E402, I100
from dh_kinematics.calibration import calibrate, fit as fit_module, held_out_rms  # noqa: E402, I100, I201, E501
from dh_kinematics.calibration.suggest import suggest  # noqa: E402
from dh_kinematics.robot_yaml import load_robot  # noqa: E402
from dh_kinematics.transforms import quaternion_from_matrix  # noqa: E402

CASES = (('ur5e', True), ('ur5e', False), ('puma560', False), ('iiwa14', True))


def _case(name, pose, rows=60, seed=40):
    """Return (robot, truth, rng, Q, Y, R): a truth and ``rows`` noisy measurements of it."""
    robot = load_robot(name)
    rng = np.random.default_rng(seed)
    truth = _truth(robot, rng)
    Q = _configs(robot, rng, rows)
    Y, R = _measure(robot, truth, Q, rng, noise=50e-6, pose=pose)
    return robot, truth, rng, Q, Y, R


def _median_time(fn, rounds):
    times = []
    for _ in range(rounds):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def _identification(robot, Q, Y, R):
    """Return (problem, start x, kept columns) of calibrate's identification fit."""
    seen = []
    lm = fit_module._levenberg_marquardt

    def recording(problem, x, active, robust, **kw):
        seen.append((problem, x.copy(), list(active), robust))
        return lm(problem, x, active, robust, **kw)
    fit_module._levenberg_marquardt = recording
    try:
        calibrate(robot, Q, Y, R, folds=0)
    finally:
        fit_module._levenberg_marquardt = lm
    return seen[-1][:3]


def fit_table(rounds):
    """Return the markdown rows of the fit against scipy's least_squares."""
    from scipy.optimize import least_squares
    lines = ['| arm, mode (60 rows) | calibrate | its fit | scipy least_squares | scipy / '
             'ours | held out: ours | scipy | nominal |', '|---|---|---|---|---|---|---|---|']
    for name, pose in CASES:
        robot, truth, rng, Q, Y, R = _case(name, pose)
        Qh = _configs(robot, rng, 40)
        Yh, _ = _measure(robot, truth, Qh, rng)
        whole, cal = _median_time(lambda: calibrate(robot, Q, Y, R, folds=0), rounds)
        problem, x0, kept = _identification(robot, Q, Y, R)
        ours, _ = _median_time(lambda: fit_module._levenberg_marquardt(problem, x0, kept, True),
                               rounds)

        def residuals(z):
            x = x0.copy()
            x[kept] = z
            return problem.residuals(x).ravel()

        def scipy_fit():
            return least_squares(residuals, x0[kept], jac='2-point', method='trf',
                                 loss='huber', f_scale=fit_module.HUBER, ftol=1e-10,
                                 xtol=1e-10, gtol=1e-10)
        theirs, sol = _median_time(scipy_fit, max(3, rounds // 2))
        x_s = x0.copy()
        x_s[kept] = sol.x
        cal_s = fit_module.Calibration(cal.model, x_s, cal.device_ref, cal.marker_ref)
        nominal = cal.report['rms_before'][0]
        lines.append(f'| {name}, {"pose" if pose else "position"} | {whole * 1e3:.1f} ms | '
                     f'{ours * 1e3:.1f} ms | {theirs * 1e3:.0f} ms ({sol.nfev} evaluations) | '
                     f'{theirs / ours:.1f}x | {held_out_rms(cal, Qh, Yh) * 1e6:.1f} um | '
                     f'{held_out_rms(cal_s, Qh, Yh) * 1e6:.1f} um | {nominal * 1e3:.2f} mm |')
        print(lines[-1], file=sys.stderr, flush=True)
    return '\n'.join(lines)


def _write_csv(path, robot, Q, Y, R):
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(list(robot.joint_names) + ['x', 'y', 'z', 'qx', 'qy', 'qz', 'qw'])
        for q, y, Rm in zip(Q, Y, R):
            w.writerow([repr(float(v)) for v in
                        list(q) + list(y) + list(quaternion_from_matrix(Rm))])


def command_table(rounds):
    """Return the markdown rows of the whole command against --help, same run."""
    robot, _, _, Q, Y, R = _case('ur5e', True)
    d = tempfile.mkdtemp()
    meas = os.path.join(d, 'meas.csv')
    _write_csv(meas, robot, Q, Y, R)
    run = [sys.executable, '-c', 'import sys; from dh_kinematics.cli import main; '
           'sys.exit(main())']
    calib = run + ['calibrate', 'ur5e', meas, '--out', os.path.join(d, 'c.yaml'), '--urdf',
                   os.path.join(d, 'c.urdf'), '--report', os.path.join(d, 'r.json')]
    env = {k: v for k, v in os.environ.items() if k != 'PYTHONDONTWRITEBYTECODE'}
    subprocess.run(calib, check=True, capture_output=True, env=env)   # bytecode written
    times = {'help': [], 'calibrate': []}
    for _ in range(rounds):
        for key, cmd in (('help', run + ['--help']), ('calibrate', calib)):
            t = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True, env=env)
            times[key].append(time.perf_counter() - t)
    h, c = np.median(times['help']), np.median(times['calibrate'])
    return ('| the command (60 rows, pose, YAML + URDF + report, 5-fold) | `--help` | '
            'calibrate | calibrate less --help |\n|---|---|---|---|\n'
            f'| median of {rounds} | {h * 1e3:.0f} ms | {c * 1e3:.0f} ms | '
            f'{(c - h) * 1e3:.0f} ms |')


def suggest_table(truths=5):
    """Return the markdown rows of --suggest against random configurations.

    Medians over ``truths`` random truths (for random configurations, a new draw each).
    """
    robot = load_robot('ur5e')
    lines = [f'| UR5e, position, 50 um noise, median of {truths} truths | suggested | random |',
             '|---|---|---|']
    for count in (12, 20, 30, 60):
        chosen = suggest(robot, count, pose=False)
        ours, random = [], []
        for t in range(truths):
            rng = np.random.default_rng(100 + t)
            truth = _truth(robot, rng)
            Qh = _configs(robot, rng, 40)
            Yh, _ = _measure(robot, truth, Qh, rng)
            for Q, out in ((chosen, ours), (_configs(robot, rng, count), random)):
                Y, _ = _measure(robot, truth, Q, rng, noise=50e-6, pose=False)
                out.append(held_out_rms(calibrate(robot, Q, Y, folds=0), Qh, Yh))
        lines.append(f'| {count} configurations | {np.median(ours) * 1e6:.1f} um | '
                     f'{np.median(random) * 1e6:.1f} um |')
    return '\n'.join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--rounds', type=int, default=7)
    args = ap.parse_args(argv)
    print(fit_table(args.rounds))
    print()
    print(command_table(args.rounds))
    print()
    print(suggest_table())


if __name__ == '__main__':
    main()
