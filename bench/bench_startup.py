"""Benchmark a fresh install: build time, size, and the first CLI calls in new processes.

For each checkout given (default: this one), in one run: a new venv (no ROS), ``pip install
CHECKOUT`` (timed: it compiles the native extension), the size of the installed dependencies,
then in fresh processes ``dh-kinematics --help``, the first ``fk ur5e`` and the first ``ik ur5e``
after the install (whatever the install left uncompiled is paid here), a second call of each,
and the first ``solve_ik`` on the Panda (numerical solver) from ``python -c``. Pass the
checkout of an older commit (``git worktree add /tmp/base <commit>``) for a same-run
comparison. Each time is the median of ``--repeat`` fresh processes, except "first" ones.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

Q_UR5E = ['0.3', '-1.2', '1.0', '-0.5', '0.4', '0.2']
PANDA = ('import time, numpy as np; t0 = time.perf_counter();'
         'from dh_kinematics.robot_yaml import load_robot; from dh_kinematics.ik import solve_ik;'
         'from dh_kinematics.kinematics import end_pose; r = load_robot("panda");'
         'q = np.array([0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.4]);'
         'res = solve_ik(r, end_pose(r, q), seed=r.q_middle); assert res.success;'
         'print(time.perf_counter() - t0)')


def _run(cmd, env, check=True):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=env['HOME_DIR'])
    dt = time.perf_counter() - t0
    if check and p.returncode != 0:
        raise RuntimeError(f'{cmd}: exit {p.returncode}: {p.stderr[-2000:]}')
    return dt, p.stdout


def _du(path):
    total = 0
    for root, _, files in os.walk(path):
        for f in files:
            fp = os.path.join(root, f)
            if not os.path.islink(fp):
                total += os.path.getsize(fp)
    return total


def _pose_args(fk_json):
    from dh_kinematics.transforms import quaternion_from_matrix
    T = np.array(json.loads(fk_json.splitlines()[0])['frames'][-1]['matrix'])
    return (['--position'] + [repr(float(v)) for v in T[:3, 3]]
            + ['--quaternion'] + [repr(float(v)) for v in quaternion_from_matrix(T[:3, :3])])


def measure(checkout, workdir, repeat):
    """Return {row: value} for one checkout installed into a new venv under workdir."""
    venv = os.path.join(workdir, 'venv')
    subprocess.run([sys.executable, '-m', 'venv', venv], check=True)
    py = os.path.join(venv, 'bin', 'python')
    exe = os.path.join(venv, 'bin', 'dh-kinematics')
    env = dict(os.environ, PATH=os.path.join(venv, 'bin') + os.pathsep + os.environ['PATH'])
    env['HOME_DIR'] = workdir          # cwd of every command: no source tree on sys.path
    for k in ('PYTHONPATH', 'AMENT_PREFIX_PATH', 'NUMBA_CACHE_DIR', 'VIRTUAL_ENV'):
        env.pop(k, None)
    src = os.path.join(workdir, 'src')
    shutil.copytree(checkout, src, ignore=shutil.ignore_patterns(
        '.venv', 'build', 'install', 'log', '.git', '__pycache__'))
    t_install, _ = _run([py, '-m', 'pip', 'install', '--disable-pip-version-check', '-q',
                         src], env)
    site = subprocess.run([py, '-c', 'import sysconfig; print(sysconfig.get_paths()["purelib"])'],
                          capture_output=True, text=True, check=True).stdout.strip()
    row = {'pip install . (s)': t_install,
           'installed packages (MB)': _du(site) / 1e6}
    fk = [exe, 'fk', 'ur5e', '--q'] + Q_UR5E + ['--json']
    row['first fk (s)'], out = _run(fk, env)
    ik = [exe, 'ik', 'ur5e'] + _pose_args(out)
    row['first ik (s)'], _ = _run(ik, env)
    row['first solve_ik, panda (s)'], _ = _run([py, '-c', PANDA], env)
    row['--help (s)'] = statistics.median(_run([exe, '--help'], env)[0] for _ in range(repeat))
    row['later fk (s)'] = statistics.median(_run(fk, env)[0] for _ in range(repeat))
    row['later ik (s)'] = statistics.median(_run(ik, env)[0] for _ in range(repeat))
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--checkout', action='append',
                    help='source tree to install (repeatable; default: this one)')
    ap.add_argument('--repeat', type=int, default=5)
    args = ap.parse_args(argv)
    checkouts = args.checkout or [os.path.dirname(os.path.dirname(os.path.abspath(__file__)))]
    results = {}
    for c in checkouts:
        with tempfile.TemporaryDirectory(prefix='dh_startup_') as d:
            label = subprocess.run(['git', '-C', c, 'log', '-1', '--format=%h %s'],
                                   capture_output=True, text=True).stdout.strip()[:40] or c
            results[label] = measure(c, d, args.repeat)
    labels = list(results)
    print('| | ' + ' | '.join(labels) + ' |')
    print('|---|' + '---|' * len(labels))
    for key in results[labels[0]]:
        print(f'| {key} | ' + ' | '.join(f'{results[k][key]:.2f}' for k in labels) + ' |')


if __name__ == '__main__':
    main()
