"""``dh-kinematics calibrate``: measurements in, a calibrated robot (YAML, URDF) out.

Nothing is written unless the whole fit succeeds; bad input raises ValueError naming the
file, line and column (the command line answers it with exit status 2).
"""

import json
import os
import sys

import numpy as np

from .export import calibrated_robot, calibrated_urdf
from .fit import calibrate
from .measurements import read_measurements
from ..robot_yaml import robot_to_yaml_string


def write_suggestion(nominal, count, out, pose=True):
    """Write ``count`` configurations to measure at (:mod:`.suggest`) as a CSV of joints."""
    from .suggest import suggest
    Q = suggest(nominal, count, pose)
    lines = [','.join(nominal.joint_names)] + [','.join(repr(float(v)) for v in q) for q in Q]
    text = '\n'.join(lines) + '\n'
    if out:
        with open(out, 'w') as f:
            f.write(text)
        print(f'wrote {out}: {count} configurations')
    else:
        sys.stdout.write(text)
    return 0


def plot_residuals(cal, path):
    """Save the per-measurement position errors before and after the fit (outliers marked)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    k = np.arange(len(cal.errors_before))
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.bar(k - 0.2, cal.errors_before * 1e3, 0.4, label='before (nominal arm)', color='0.6')
    ax.bar(k + 0.2, cal.errors_after * 1e3, 0.4, label='after', color='tab:blue')
    out = cal.report['outliers']
    if out:
        ax.plot(out, cal.errors_after[out] * 1e3, 'rv', label='outliers')
    ax.set_yscale('log')
    ax.set_xlabel('measurement (row, 0-based)')
    ax.set_ylabel('position error (mm)')
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def run(nominal, measurements, out, urdf=None, report=None, sigma_position=5e-5,
        sigma_angle=5e-4, plot=None):
    """Calibrate ``nominal`` (a Robot) from the CSV ``measurements``; write the outputs."""
    for name, v in (('--sigma-position', sigma_position), ('--sigma-angle', sigma_angle)):
        if not v > 0:
            raise ValueError(f'{name}: must be positive, got {v}')
    for path in (out, urdf, report, plot):
        if path and not os.path.isdir(os.path.dirname(os.path.abspath(path))):
            raise ValueError(f'{path}: its folder does not exist')
    m = read_measurements(measurements, nominal)
    for w in m.warnings:
        print(f'warning: {w}', file=sys.stderr)
    cal = calibrate(nominal, m.Q, m.Y, m.R, sigma_position, sigma_angle)
    robot = calibrated_robot(nominal, cal)
    text = robot_to_yaml_string(robot)
    urdf_text = calibrated_urdf(nominal, cal) if urdf else None
    with open(out, 'w') as f:
        f.write(text)
    if urdf_text is not None:
        with open(urdf, 'w') as f:
            f.write(urdf_text)
    if report:
        with open(report, 'w') as f:
            json.dump(cal.report, f, indent=1)
    if plot:
        plot_residuals(cal, plot)
    rep = cal.report
    before, after = rep['rms_before'], rep['rms_after']
    cv = rep.get('cross_validated_rms')
    print(f'{rep["rows"]} measurements ({rep["mode"]}): RMS {before[0] * 1e3:.4f} mm before, '
          f'{after[0] * 1e3:.4f} mm after' + (f', {cv[0] * 1e3:.4f} mm cross-validated'
                                              if cv else '') +
          (f'; angle {before[1]:.3g} -> {after[1]:.3g} rad' if after[1] is not None else ''))
    print(f'{len(rep["parameters"])} parameters fitted, {len(rep["left_out"])} left out '
          f'(not identifiable from these data), condition number '
          f'{rep["condition_number"]:.3g}; outliers (rows): {rep["outliers"] or "none"}')
    print(f'wrote {out}' + ''.join(f', {p}' for p in (urdf, report, plot) if p))
    return 0
