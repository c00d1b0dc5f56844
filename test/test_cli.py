"""The dh-kinematics command line: every command and flag, JSON checked against the core."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.cli import main
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms import quaternion_from_matrix

UR = load_robot('ur5e')


def _num(x):
    return repr(float(x))


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_check_prints_the_dh_table(capsys):
    code, out, _ = run(capsys, 'check', 'stanford_arm')
    assert code == 0
    assert 'stanford_arm: 6 joints, standard DH (Spong eq. 3.10)' in out
    assert 'd_3*' in out and 'theta_1*' in out and 'theta_3*' not in out   # joint 3 prismatic
    assert '* joint variable' in out
    code, out, _ = run(capsys, 'check', 'panda')
    assert code == 0 and 'modified DH (Craig)' in out and 'a_{i-1} (m)' in out


def test_check_names_the_family_whatever_the_convention(capsys, tmp_path):
    """The family is read from the axes: the KR5 as shipped and in Craig's convention,
    axes 1, 2, 3 meeting (the chain read from the end), axes 1 and 2 meeting."""
    from dh_kinematics.robot_yaml import robot_to_yaml_string
    from test_ik_geometric import base_wrist_5_6, kr5_modified, shoulder_arm
    code, out, _ = run(capsys, 'check', 'kuka_kr5')
    assert code == 0 and 'analytic IK: wrist_2_3_parallel (closed form, all solutions)' in out
    for make, name in [(kr5_modified, 'wrist_2_3_parallel'),
                       (base_wrist_5_6, 'base_wrist_5_6_intersecting'),
                       (shoulder_arm, 'wrist_1_2_intersecting')]:
        path = tmp_path / 'arm.yaml'
        path.write_text(robot_to_yaml_string(make()))
        code, out, _ = run(capsys, 'check', str(path))
        assert code == 0 and f'analytic IK: {name} (closed form, all solutions)' in out, out
        assert f'not {name}' not in out


def test_check_invalid_file_exit_1(capsys, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('robot: {name: x, convention: standard, units: {length: m, angle: rad}}\n'
                   'joints: [{name: j, type: revolute, a: 0, alpha: 0, d: 0, theta: x, '
                   'limits: {lower: 0, upper: 1}, frame: f}]\n')
    code, _, err = run(capsys, 'check', str(bad))
    assert code == 1
    assert "joints[0] (j): theta: expected a number, got 'x'" in err


def test_fk_json_matches_the_core(capsys):
    q = [0.1, -0.5, 0.7, 0.2, -0.3, 0.9]
    code, out, _ = run(capsys, 'fk', 'ur5e', '--q', *map(str, q), '--json')
    assert code == 0
    doc = json.loads(out)
    assert doc['robot'] == 'ur5e'
    assert [f['name'] for f in doc['frames']] == list(UR.frame_names)
    np.testing.assert_allclose([f['matrix'] for f in doc['frames']],
                               kin.forward_kinematics(UR, q), atol=1e-15)


def test_fk_degrees_text_and_matrix(capsys):
    code, out, _ = run(capsys, 'fk', 'ur5e', '--q', '0', '-90', '90', '0', '45', '0', '--deg',
                       '--matrix')
    assert code == 0
    T = kin.end_pose(UR, np.radians([0, -90, 90, 0, 45, 0]))
    last = [ln for ln in out.splitlines() if ln.startswith('tool0')][0]
    assert f'{T[0, 3]:+.6f}' in last
    q = quaternion_from_matrix(T[:3, :3])
    assert f'{q[3]:+.6f}' in last
    assert out.count('    [') == 4 * len(UR.frame_names)


def test_fk_batch_file(capsys, tmp_path):
    Q = np.random.default_rng(1).uniform(-1, 1, (5, 6))
    f = tmp_path / 'q.csv'
    f.write_text('# q1..q6\n' + '\n'.join(','.join(map(_num, r)) for r in Q) + '\n')
    code, out, _ = run(capsys, 'fk', 'ur5e', '--q-file', str(f), '--json')
    assert code == 0
    docs = [json.loads(ln) for ln in out.splitlines()]
    assert len(docs) == 5
    for d, q in zip(docs, Q):
        np.testing.assert_allclose(d['frames'][-1]['matrix'], kin.end_pose(UR, q), atol=1e-15)


def _pose_args(T):
    q = quaternion_from_matrix(T[:3, :3])
    return ['--position', *map(_num, T[:3, 3]), '--quaternion', *map(_num, q)]


def test_ik_json_solution_reaches_the_target(capsys):
    q = np.array([0.3, -1.2, 1.1, -0.4, 0.8, 0.2])
    T = kin.end_pose(UR, q)
    code, out, _ = run(capsys, 'ik', 'ur5e', *_pose_args(T), '--seed', *map(str, q + 0.1),
                       '--json')
    assert code == 0
    doc = json.loads(out)
    assert doc['success'] is True and doc['error'] is None and len(doc['solutions']) == 1
    T_sol = kin.end_pose(UR, doc['solutions'][0])
    assert np.linalg.norm(T_sol[:3, 3] - T[:3, 3]) < 1e-6


def test_ik_unreachable_exit_1(capsys):
    code, out, err = run(capsys, 'ik', 'ur5e', '--position', '5', '0', '0', '--quaternion',
                         '0', '0', '0', '1', '--json')
    assert code == 1
    doc = json.loads(out)
    assert doc['success'] is False and doc['solutions'] == [] and 'reach' in doc['error']
    code, out, err = run(capsys, 'ik', 'ur5e', '--position', '5', '0', '0', '--quaternion',
                         '0', '0', '0', '1')
    assert code == 1 and 'no solution' in err


def test_ik_all_and_pose_file(capsys, tmp_path):
    rng = np.random.default_rng(2)
    rows = []
    for _ in range(3):
        T = kin.end_pose(UR, rng.uniform(-2, 2, 6))
        rows.append(list(T[:3, 3]) + list(quaternion_from_matrix(T[:3, :3])))
    f = tmp_path / 'poses.csv'
    f.write_text('\n'.join(' '.join(map(_num, r)) for r in rows) + '\n')
    code, out, _ = run(capsys, 'ik', 'ur5e', '--pose-file', str(f), '--json', '--all')
    docs = [json.loads(ln) for ln in out.splitlines()]
    assert len(docs) == 3
    for d, r in zip(docs, rows):
        if d['success']:
            for s in d['solutions']:
                assert np.linalg.norm(kin.end_pose(UR, s)[:3, 3] - r[:3]) < 1e-6
    assert code == (0 if all(d['success'] for d in docs) else 1)


@pytest.mark.parametrize('args,text', [
    (['fk', 'ur5e', '--q', '1', '2'], 'ur5e has 6 joints'),
    (['fk', 'no_robot', '--q', '0'], 'neither a file nor a shipped robot'),
    (['fk', 'ur5e'], 'exactly one of --q or --q-file'),
    (['fk', 'ur5e', '--q', '0', '0', '0', '0', '0', 'nan'], 'values must be finite'),
    (['fk', 'ur5e', '--q', 'a'], "invalid float value: 'a'"),
    (['ik', 'ur5e', '--position', '0', '0', '0', '--quaternion', '0', '0', '0', '2'],
     'not a unit quaternion'),
    (['ik', 'ur5e', '--position', '0', '0', '0'], '--quaternion QX QY QZ QW are required'),
    (['ik', 'ur5e', '--position', '0', '0', '0.5', '--quaternion', '0', '0', '0', '1',
      '--timeout', '0'], '--timeout must be positive'),
    (['ik', 'ur5e', '--position', '0', '0', '0.5', '--quaternion', '0', '0', '0', '1',
      '--seed', '1'], '--seed: ur5e has 6 joints'),
    (['fk', 'ur5e', '--q-file', '/no/such/file.csv'], 'No such file'),
    (['frobnicate'], "invalid choice: 'frobnicate'"),
])
def test_bad_input_one_line_exit_2(capsys, args, text):
    code, out, err = run(capsys, *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('dh-kinematics: error: '), err
    assert text in lines[0]


def test_urdf_to_file_and_stdout(capsys, tmp_path):
    out_file = tmp_path / 'ur5e.urdf'
    assert run(capsys, 'urdf', 'ur5e', '-o', str(out_file))[0] == 0
    text = out_file.read_text()
    assert '<robot name="ur5e">' in text
    code, out, _ = run(capsys, 'urdf', 'panda')
    assert code == 0 and '<robot name="panda">' in out


def test_plot_writes_a_png(capsys, tmp_path):
    png = tmp_path / 'arm.png'
    code, out, _ = run(capsys, 'plot', 'ur5e', '--q', '0', '-90', '90', '-90', '-90', '0',
                       '--deg', '-o', str(png))
    assert code == 0
    data = png.read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 20_000


def test_console_script_entry_point():
    """The installed dh-kinematics executable runs without ROS in its environment."""
    try:
        from ament_index_python.packages import get_package_prefix
        exe = os.path.join(get_package_prefix('dh_kinematics'), 'lib', 'dh_kinematics',
                           'dh-kinematics')
    except Exception:  # noqa: B902
        exe = None
    cmd = [exe] if exe and os.access(exe, os.X_OK) else \
        [sys.executable, '-m', 'dh_kinematics.cli']
    env = {k: v for k, v in os.environ.items() if not k.startswith(('ROS_', 'RMW_'))}
    r = subprocess.run(cmd + ['fk', 'spong_planar_elbow', '--q', '0', '90', '--deg', '--json'],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    frames = json.loads(r.stdout)['frames']
    np.testing.assert_allclose(np.array(frames[-1]['matrix'])[:3, 3], [1.0, 0.8, 0.0],
                               atol=1e-15)


def test_pip_install_puts_dh_kinematics_on_the_path(tmp_path):
    """``pip install .`` installs the package and the dh-kinematics command (no ROS needed)."""
    import shutil
    root = os.path.join(os.path.dirname(__file__), '..')
    src = tmp_path / 'src'            # a copy: setuptools writes build/ and egg-info there
    src.mkdir()
    for name in ('setup.py', 'setup.cfg', 'package.xml', 'pyproject.toml'):
        shutil.copy(os.path.join(root, name), src / name)
    for name in ('dh_kinematics', 'native', 'config', 'launch', 'resource', 'scripts'):
        shutil.copytree(os.path.join(root, name), src / name,
                        ignore=shutil.ignore_patterns('__pycache__', '*.pyc', '*.so'))
    target = tmp_path / 'site'
    r = subprocess.run([sys.executable, '-m', 'pip', 'install', '-q', '--no-deps',
                        '--no-build-isolation', '--no-compile', '--disable-pip-version-check',
                        '--target', str(target), str(src)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    exe = target / 'bin' / 'dh-kinematics'
    assert exe.exists(), sorted(os.listdir(target))
    assert (target / 'dh_kinematics' / 'py.typed').exists()
    env = {k: v for k, v in os.environ.items() if not k.startswith(('ROS_', 'RMW_'))}
    env['PYTHONPATH'] = str(target)
    r = subprocess.run([str(exe), 'check', 'ur5e'], capture_output=True, text=True, env=env,
                       timeout=120, cwd=str(tmp_path))
    assert r.returncode == 0 and 'analytic IK: three_parallel' in r.stdout, r.stderr
    # the native extension was compiled by the install, and is the one imported
    r = subprocess.run([sys.executable, '-c', 'import dh_kinematics._native as n; '
                        'print(n.__file__)'], capture_output=True, text=True, env=env,
                       timeout=60, cwd=str(tmp_path))
    assert r.returncode == 0 and r.stdout.startswith(str(target / 'dh_kinematics')), r.stderr


def _pose7(T):
    return [*map(_num, T[:3, 3]), *map(_num, quaternion_from_matrix(T[:3, :3]))]


def test_path_json_ends_on_the_last_waypoint_and_csv_has_a_row_per_point(capsys, tmp_path):
    q0 = np.array([0.0, -1.2, 1.4, -1.7, -1.57, 0.3])
    T0 = kin.end_pose(UR, q0)
    T1, T2 = T0.copy(), T0.copy()
    T1[:3, 3] += [0.0, 0.2, 0.0]
    T2[:3, 3] += [0.0, 0.2, -0.1]
    start = ['--start', *map(str, q0)]
    code, out, err = run(capsys, 'path', 'ur5e', *start, '--to', *_pose7(T1), '--to',
                         *_pose7(T2), '--max-step', '0.03', '--json')
    assert code == 0, err
    doc = json.loads(out)
    assert doc['complete'] and doc['fraction'] == 1.0 and doc['waypoints_reached'] == 2
    # 0.2 m and 0.1 m at 0.03 m: floor(6.7) + 1 = 7 and floor(3.3) + 1 = 4 steps
    assert doc['solver'] == 'closed_form:three_parallel' and len(doc['q']) == 1 + 7 + 4
    np.testing.assert_allclose(kin.end_pose(UR, doc['q'][-1]), T2, atol=1e-9)
    np.testing.assert_allclose(kin.end_pose(UR, doc['q'][7]), T1, atol=1e-9)
    f = tmp_path / 'w.csv'
    f.write_text('# x y z qx qy qz qw\n' + ','.join(_pose7(T1)) + '\n')
    code, out, err = run(capsys, 'path', 'ur5e', '--from', *_pose7(T0), '--seed',
                         *map(str, np.degrees(q0)),
                         '--waypoints', str(f), '--deg', '--max-step', '0.03')
    assert code == 0 and 'fraction 1' in err
    lines = out.splitlines()
    assert lines[0] == ','.join(UR.joint_names) and len(lines) == 1 + 1 + 7
    np.testing.assert_allclose(np.radians([float(v) for v in lines[1].split(',')]), q0,
                               atol=1e-9)


def test_path_out_of_reach_exits_1_and_bad_input_2(capsys):
    q0 = ['0', '-1.2', '1.4', '-1.7', '-1.57', '0.3']
    far = ['3', '0', '0.4', '0', '0', '0', '1']
    code, out, err = run(capsys, 'path', 'ur5e', '--start', *q0, '--to', *far, '--json')
    assert code == 1
    doc = json.loads(out)
    assert not doc['complete'] and 0 < doc['fraction'] < 1 and 'step' in doc['reason']
    for args, match in [
            (['--to', *far], 'give the start'),
            (['--start', *q0], 'give the waypoints'),
            (['--start', *q0, '--to', '0', '0', '0', '0', '0', '0', '2'], 'quaternion'),
            (['--start', *q0, '--to', *far, '--max-step', '0'], 'max_step = 0.0'),
            (['--start', '0', '0', '--to', *far], '--start: ur5e has 6 joints')]:
        code, _, err = run(capsys, 'path', 'ur5e', *args)
        assert code == 2 and match in err, (args, err)
